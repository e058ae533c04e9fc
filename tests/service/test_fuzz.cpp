// Fuzzed scenarios against the parser and a real daemon: random mutations of the examples
// (bytes flipped, spans deleted or repeated, truncation, numbers replaced by extreme values,
// values replaced by ones of the wrong type, oversized arrays and strings). Every input is
// either rejected by the parser with a ScenarioError, or answered by ValidateScenario, and
// SubmitRun then answers INVALID_ARGUMENT exactly when validation found errors (or
// RESOURCE_EXHAUSTED past the operator's limits); nothing crashes or wedges the daemon.
// DEBRIS_FUZZ_SECONDS (default 20) bounds the time, DEBRIS_FUZZ_SEED picks the sequence.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "client.hpp"
#include "daemon_process.hpp"
#include "debris/core/error.hpp"
#include "debris/scenario/load.hpp"

using namespace debris;

namespace {

struct Seed {
  std::string text;
  scenario::Format format;
};

std::vector<Seed> examples() {
  std::vector<Seed> seeds;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(DEBRIS_SOURCE_DIR) / "examples")) {
    const auto ext = entry.path().extension();
    if (ext != ".json" && ext != ".txtpb") continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    seeds.push_back({text.str(), ext == ".json" ? scenario::Format::json : scenario::Format::text});
  }
  return seeds;
}

class Mutator {
 public:
  explicit Mutator(unsigned seed) : rng_(seed) {}

  std::string mutate(std::string s) {
    const int rounds = 1 + static_cast<int>(pick(3));
    for (int r = 0; r < rounds; ++r) s = once(std::move(s));
    return s;
  }

 private:
  std::size_t pick(std::size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }

  // Start and end of a number token at or after a random position (or npos).
  std::pair<std::size_t, std::size_t> number_at(const std::string& s) {
    const auto start = s.find_first_of("0123456789", pick(s.size()));
    if (start == std::string::npos) return {start, start};
    auto b = start;
    while (b > 0 && std::string_view("0123456789.-+eE").find(s[b - 1]) != std::string_view::npos)
      --b;
    auto e = start;
    while (e < s.size() && std::string_view("0123456789.-+eE").find(s[e]) != std::string_view::npos)
      ++e;
    return {b, e};
  }

  std::string once(std::string s) {
    static const char* extremes[] = {
        "-1", "0",          "1e308", "-1e308",   "1e-320",      "\"NaN\"", "\"Infinity\"",
        "-0", "4294967296", "1.5",   "99999999", "-2147483649", "1e400"};
    static const char* wrong[] = {"\"text\"", "[]",     "{}",   "null",
                                  "true",     "[1, 2]", "\"\"", "{\"x\": 1}"};
    if (s.empty()) return "{";
    switch (pick(8)) {
      case 0:  // a byte replaced
        s[pick(s.size())] = static_cast<char>(32 + pick(95));
        return s;
      case 1: {  // a span deleted
        const auto at = pick(s.size());
        return s.erase(at, pick(std::min<std::size_t>(64, s.size() - at) + 1));
      }
      case 2:  // truncated
        return s.substr(0, pick(s.size()));
      case 3: {  // a span repeated
        const auto at = pick(s.size());
        const auto span = s.substr(at, pick(64) + 1);
        return s.insert(pick(s.size()), span);
      }
      case 4: {  // a number replaced by an extreme value
        const auto [b, e] = number_at(s);
        if (b == std::string::npos) return s;
        return s.replace(b, e - b, extremes[pick(std::size(extremes))]);
      }
      case 5: {  // a value replaced by one of the wrong type
        const auto [b, e] = number_at(s);
        if (b == std::string::npos) return s;
        return s.replace(b, e - b, wrong[pick(std::size(wrong))]);
      }
      case 6: {  // a number replaced by an oversized array
        const auto [b, e] = number_at(s);
        if (b == std::string::npos) return s;
        std::string big = "[";
        for (int k = 0; k < 20000; ++k) big += (k ? ",1" : "1");
        return s.replace(b, e - b, big + "]");
      }
      default: {  // a string made very long
        const auto quote = s.find('"', pick(s.size()));
        if (quote == std::string::npos) return s;
        return s.insert(quote + 1, std::string(200000 + pick(1000), 'a'));
      }
    }
  }

  std::mt19937 rng_;
};

}  // namespace

TEST(Fuzz, MutatedScenariosGetClearErrorsAndTheDaemonServesOn) {
  const double seconds =
      std::getenv("DEBRIS_FUZZ_SECONDS") ? std::atof(std::getenv("DEBRIS_FUZZ_SECONDS")) : 20;
  const unsigned seed =
      std::getenv("DEBRIS_FUZZ_SEED") ? std::atoi(std::getenv("DEBRIS_FUZZ_SEED")) : 12345;
  const auto dir = test_support::fresh_dir("fuzz");
  // Limits keep an accepted mutant small; it is cancelled at once.
  test_support::DaemonProcess daemon(
      dir / "data", 1, 1,
      {"--max-points", "2e5", "--max-sim-time", "100", "--max-output-bytes", "1e9"});
  client::Client c(daemon.address());
  const auto seeds = examples();
  ASSERT_GE(seeds.size(), 5u);
  Mutator mutator(seed);
  long inputs = 0, parse_errors = 0, invalid = 0, valid = 0, over_limit = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    const Seed& base = seeds[inputs % seeds.size()];
    const std::string text = mutator.mutate(base.text);
    ++inputs;
    v1::Scenario s;
    try {
      s = scenario::parse_scenario(text, base.format);
    } catch (const ScenarioError& e) {
      ++parse_errors;
      EXPECT_FALSE(std::string(e.what()).empty());
      continue;
    }
    // A parse that throws anything else fails the test (gtest reports the exception).
    v1::ValidateScenarioResponse checked;
    ASSERT_NO_THROW(checked = c.validate(s)) << "input " << inputs << ":\n" << text.substr(0, 2000);
    for (const auto& e : checked.errors()) EXPECT_FALSE(e.field().empty() || e.reason().empty());
    try {
      const auto run = c.submit(s);
      EXPECT_TRUE(checked.valid()) << "accepted although validation found errors";
      ++valid;
      try {
        c.cancel(run.id());
      } catch (const client::ClientError&) {
        // It may have finished (or failed) already.
      }
    } catch (const client::ClientError& e) {
      if (e.code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
        ++over_limit;
        EXPECT_NE(std::string(e.what()).find("limit"), std::string::npos) << e.what();
        continue;
      }
      ASSERT_EQ(e.code(), grpc::StatusCode::INVALID_ARGUMENT) << e.what();
      EXPECT_FALSE(checked.valid());
      ++invalid;
    }
  }
  std::printf(
      "fuzz (seed %u, %.0f s): %ld inputs: %ld rejected by the parser, %ld invalid "
      "(INVALID_ARGUMENT), %ld over a limit, %ld valid and accepted\n",
      seed, seconds, inputs, parse_errors, invalid, over_limit, valid);
  EXPECT_GT(inputs, 50);
  EXPECT_GT(parse_errors, 0);
  EXPECT_GT(invalid, 0);
  EXPECT_TRUE(daemon.alive());
  // Still serving, and every accepted run ends.
  for (const auto& run : c.list()) {
    const auto done = c.watch(run.id(), 0, [](const v1::RunEvent&) { return true; });
    EXPECT_GE(done, 1);
  }
  for (const auto& run : c.list())
    EXPECT_TRUE(run.state() == v1::CANCELLED || run.state() == v1::SUCCEEDED ||
                run.state() == v1::FAILED)
        << run.id();
  test_support::remove_dir(dir);
}
