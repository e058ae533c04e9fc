#include "debris/scenario/load.hpp"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <sstream>

#include "debris/core/error.hpp"

namespace debris::scenario {

namespace {

// Collects text-format parse errors as "line L, column C: message".
class TextErrors : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, int column, const std::string& message) override {
    if (text.empty())
      text = "line " + std::to_string(line + 1) + ", column " + std::to_string(column + 1) + ": " +
             message;
  }
  std::string text;
};

std::string read_text(const std::filesystem::path& path, const std::string& field) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ScenarioError(field, "cannot read '" + path.string() + "': no such file");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw ScenarioError(field, "cannot read '" + path.string() + "'");
  return text.str();
}

void inline_grid(v1::AsciiGrid& grid, const std::filesystem::path& base_dir,
                 const std::string& field) {
  if (grid.path().empty()) return;
  std::filesystem::path file(grid.path());
  if (file.is_relative()) file = base_dir / file;
  grid.set_content(read_text(file, field + ".path"));
  grid.clear_path();
}

}  // namespace

v1::Scenario parse_scenario(std::string_view text, Format format) {
  v1::Scenario scenario;
  if (format == Format::json) {
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = false;
    const auto status = google::protobuf::util::JsonStringToMessage(
        google::protobuf::StringPiece(text.data(), text.size()), &scenario, options);
    if (!status.ok())
      throw ScenarioError("", "not a valid scenario (JSON): " + std::string(status.message()));
  } else {
    google::protobuf::TextFormat::Parser parser;
    TextErrors errors;
    parser.RecordErrorsTo(&errors);
    if (!parser.ParseFromString(std::string(text), &scenario))
      throw ScenarioError("", "not a valid scenario (text format): " + errors.text);
  }
  return scenario;
}

v1::Scenario load_scenario_file(const std::filesystem::path& path) {
  const auto text = read_text(path, "");
  const auto ext = path.extension().string();
  const bool is_text = ext == ".txtpb" || ext == ".textproto" || ext == ".pbtxt";
  auto scenario = parse_scenario(text, is_text ? Format::text : Format::json);
  inline_files(scenario, path.parent_path());
  return scenario;
}

void inline_files(v1::Scenario& scenario, const std::filesystem::path& base_dir) {
  if (scenario.has_particles()) {
    auto& model = *scenario.mutable_particles();
    for (int i = 0; i < model.walls_size(); ++i) {
      auto& wall = *model.mutable_walls(i);
      if (wall.has_terrain() && wall.terrain().terrain().has_raster())
        inline_grid(*wall.mutable_terrain()->mutable_terrain()->mutable_raster(), base_dir,
                    "particles.walls[" + std::to_string(i) + "].terrain.terrain.raster");
    }
    return;
  }
  if (!scenario.has_shallow()) return;
  auto& model = *scenario.mutable_shallow();
  if (model.terrain().has_raster())
    inline_grid(*model.mutable_terrain()->mutable_raster(), base_dir, "shallow.terrain.raster");
  for (int i = 0; i < model.initial_masses_size(); ++i) {
    auto& mass = *model.mutable_initial_masses(i);
    if (mass.has_depth_raster())
      inline_grid(*mass.mutable_depth_raster(), base_dir,
                  "shallow.initial_masses[" + std::to_string(i) + "].depth_raster");
  }
}

std::string to_json(const v1::Scenario& scenario) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(scenario, &json, options);
  return json;
}

}  // namespace debris::scenario
