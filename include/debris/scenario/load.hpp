#pragma once
// Scenario files: JSON through protobuf's JSON mapping (unknown fields are an error) or
// protobuf text format. The proto is the one schema.
#include <filesystem>
#include <string>
#include <string_view>

#include "debris/v1/scenario.pb.h"

namespace debris::scenario {

enum class Format { json, text };

// Throws ScenarioError with the parser's reason.
v1::Scenario parse_scenario(std::string_view text, Format format = Format::json);

// Reads a file (.json, or .txtpb / .textproto / .pbtxt for text format) and inlines the
// files it refers to (rasters), so the scenario is self-contained. Throws ScenarioError.
v1::Scenario load_scenario_file(const std::filesystem::path& path);

// Replaces every raster `path` by the file's content, resolved against base_dir.
void inline_files(v1::Scenario& scenario, const std::filesystem::path& base_dir);

std::string to_json(const v1::Scenario& scenario);

}  // namespace debris::scenario
