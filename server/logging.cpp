#include "logging.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <ctime>

namespace debris::server {

std::string json_escaped(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20) {
      char code[8];
      std::snprintf(code, sizeof code, "\\u%04x", c);
      out += code;
    } else {
      out += ch;
    }
  }
  return out;
}

namespace {

// The run id a message is about: "run r<12 hex>" at its start, or empty.
std::string_view run_of(std::string_view message) {
  constexpr std::string_view prefix = "run ";
  constexpr std::size_t length = 13;  // 'r' and 12 hex digits (RunManager's ids)
  if (!message.starts_with(prefix) || message.size() < prefix.size() + length) return {};
  const auto id = message.substr(prefix.size(), length);
  if (id[0] != 'r' || id.substr(1).find_first_not_of("0123456789abcdef") != std::string_view::npos)
    return {};
  return id;
}

}  // namespace

void JsonLogFormatter::format(const spdlog::details::log_msg& msg, spdlog::memory_buf_t& dest) {
  const auto since_epoch = msg.time.time_since_epoch();
  const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(since_epoch);
  const auto millis =
      std::chrono::duration_cast<std::chrono::milliseconds>(since_epoch - seconds).count();
  const std::time_t t = seconds.count();
  std::tm utc{};
  gmtime_r(&t, &utc);
  char time[96];
  std::snprintf(time, sizeof time, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(millis));
  const std::string_view message(msg.payload.data(), msg.payload.size());
  const auto level = spdlog::level::to_string_view(msg.level);
  std::string line = std::string("{\"time\":\"") + time + "\",\"level\":\"" +
                     std::string(level.data(), level.size()) + "\"";
  const auto run = run_of(message);
  if (!run.empty()) line += ",\"run\":\"" + std::string(run) + "\"";
  line += ",\"message\":\"" + json_escaped(message) + "\"}\n";
  dest.append(line.data(), line.data() + line.size());
}

std::unique_ptr<spdlog::formatter> JsonLogFormatter::clone() const {
  return std::make_unique<JsonLogFormatter>();
}

void configure_logging(LogFormat format) {
  if (format == LogFormat::json) spdlog::set_formatter(std::make_unique<JsonLogFormatter>());
}

}  // namespace debris::server
