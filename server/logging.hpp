#pragma once
// debrisd's log lines: spdlog's text, or with --log-format json one JSON object per line,
// {"time": "2026-12-14T04:30:00.123Z", "level": "info", "run": "r0123456789ab", "message": ...},
// where "run" is present on every line about a run (the lines that begin "run <id>").
#include <spdlog/formatter.h>

#include <memory>
#include <string>
#include <string_view>

namespace debris::server {

enum class LogFormat { text, json };

// Sets the format of the default logger.
void configure_logging(LogFormat format);

// The formatter of the JSON lines.
class JsonLogFormatter final : public spdlog::formatter {
 public:
  void format(const spdlog::details::log_msg& msg, spdlog::memory_buf_t& dest) override;
  std::unique_ptr<spdlog::formatter> clone() const override;
};

// `text` as the inside of a JSON string (quotes, backslashes and control characters escaped).
std::string json_escaped(std::string_view text);

}  // namespace debris::server
