// The debris command line: exit codes scripts rely on, JSON output, local mode.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <fstream>
#include <sstream>

#include "daemon_process.hpp"
#include "debris/io/result_file.hpp"
#include "debris/scenario/load.hpp"
#include "service_helpers.hpp"

using namespace debris;

namespace {

struct Result {
  int code;
  std::string out;
};

// Runs the CLI with `args`; stdout and stderr together.
Result cli(const std::string& args, const std::filesystem::path& dir) {
  const auto out = dir / "cli.out";
  const int status = std::system(
      (std::string(DEBRIS_CLI_PATH) + " " + args + " > " + out.string() + " 2>&1").c_str());
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

// A small copy of the example flume, written to dir/small.json.
std::string small_scenario(const std::filesystem::path& dir, double bed_friction = 29) {
  auto s = scenario::load_scenario_file(std::filesystem::path(DEBRIS_SOURCE_DIR) /
                                        "examples/flume.json");
  s.set_end_time(0.3);
  s.clear_output_times();
  s.set_output_interval(0.1);
  s.mutable_shallow()->mutable_grid()->set_cells_x(108);
  s.mutable_shallow()->mutable_grid()->set_cells_y(4);
  s.mutable_shallow()->mutable_material()->set_bed_friction_deg(bed_friction);
  const auto path = dir / (bed_friction == 29 ? "small.json" : "bad.json");
  std::ofstream(path) << scenario::to_json(s);
  return path.string();
}

}  // namespace

TEST(Cli, ValidateAndLocalRun) {
  const auto dir = test_support::fresh_dir("cli_local");
  const auto good = small_scenario(dir), bad = small_scenario(dir, 95);
  EXPECT_EQ(cli("validate " + good, dir).code, 0);
  const auto invalid = cli("validate " + bad, dir);
  EXPECT_EQ(invalid.code, 2);
  EXPECT_NE(invalid.out.find("shallow.material.bed_friction_deg"), std::string::npos)
      << invalid.out;
  EXPECT_EQ(cli("validate " + (dir / "missing.json").string(), dir).code, 2);
  const auto run = cli("run " + good + " -o " + (dir / "out").string(), dir);
  EXPECT_EQ(run.code, 0) << run.out;
  EXPECT_EQ(io::list_snapshots(dir / "out/result.h5").size(), 4u);
  test_support::remove_dir(dir);
}

// The particle example validates and runs locally (its first millisecond).
TEST(Cli, ParticlesExampleLocalRun) {
  const auto dir = test_support::fresh_dir("cli_particles");
  const auto s = test_support::example("dam_break_sph.json", 0.001);
  const auto path = dir / "sph.json";
  std::ofstream(path) << scenario::to_json(s);
  const auto valid = cli("validate " + path.string(), dir);
  EXPECT_EQ(valid.code, 0) << valid.out;
  EXPECT_NE(valid.out.find("particles/sph ~6400 fluid particles"), std::string::npos) << valid.out;
  const auto run = cli("run " + path.string() + " -o " + (dir / "out").string(), dir);
  EXPECT_EQ(run.code, 0) << run.out;
  const auto snapshots = io::list_snapshots(dir / "out/result.h5");
  ASSERT_EQ(snapshots.size(), 2u);
  std::vector<long> shape;
  (void)io::read_field(dir / "out/result.h5", 1, "velocity", shape);
  EXPECT_EQ(shape, (std::vector<long>{6400, 3}));
  test_support::remove_dir(dir);
}

// The boulder example runs locally with its gauges as CSV: a header with units, one row at
// t = 0 and one per gauge interval.
TEST(Cli, BoulderExampleWritesItsGaugesAsCsv) {
  const auto dir = test_support::fresh_dir("cli_boulders");
  auto s = test_support::example("dam_break_boulders.json", 0.002);
  s.set_gauge_interval(0.001);
  const auto path = dir / "boulders.json";
  std::ofstream(path) << scenario::to_json(s);
  const auto run =
      cli("run " + path.string() + " -o " + (dir / "out").string() + " --gauges-csv", dir);
  EXPECT_EQ(run.code, 0) << run.out;
  std::ifstream csv(dir / "out/gauges.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("time (s),step,boulder_0_sph_force_x (N),", 0), 0u) << header;
  int rows = 0;
  while (std::getline(csv, row)) ++rows;
  EXPECT_EQ(rows, 3);
  test_support::remove_dir(dir);
}

TEST(Cli, ExitCodesAgainstADaemon) {
  const auto dir = test_support::fresh_dir("cli_remote");
  EXPECT_EQ(cli("--server 127.0.0.1:1 list", dir).code, 5) << "cannot connect";
  test_support::DaemonProcess daemon(dir / "data");
  const std::string server = "--server " + daemon.address() + " ";
  const auto submitted = cli(server + "submit --watch " + small_scenario(dir), dir);
  EXPECT_EQ(submitted.code, 0) << submitted.out;
  EXPECT_NE(submitted.out.find("SUCCEEDED"), std::string::npos) << submitted.out;
  EXPECT_NE(submitted.out.find("results:"), std::string::npos) << submitted.out;
  EXPECT_EQ(cli(server + "submit " + small_scenario(dir, 95), dir).code, 2);
  EXPECT_EQ(cli(server + "get nope", dir).code, 3);
  const auto listed = cli(server + "--json list", dir);
  EXPECT_EQ(listed.code, 0);
  EXPECT_EQ(listed.out.rfind("{", 0), 0u) << listed.out;
  const auto id = listed.out.substr(listed.out.find("\"id\":\"") + 6, 13);
  EXPECT_EQ(cli(server + "fetch " + id + " -o " + (dir / "r.h5").string(), dir).code, 0);
  EXPECT_EQ(io::list_snapshots(dir / "r.h5").size(), 4u);
  EXPECT_EQ(cli(server + "fetch " + id + " --snapshot 2 -o " + (dir / "s.h5").string(), dir).code,
            0);
  EXPECT_TRUE(std::filesystem::exists(dir / "s.h5"));
  // A shallow run has no gauges: the CSV is its header.
  EXPECT_EQ(cli(server + "fetch " + id + " --gauges -o " + (dir / "g.csv").string(), dir).code, 0);
  std::ifstream gauges(dir / "g.csv");
  std::string header;
  std::getline(gauges, header);
  EXPECT_EQ(header, "time (s),step");
  EXPECT_FALSE(std::filesystem::exists(dir / "g.csv.result.h5"));
  const auto watched = cli(server + "--json watch " + id, dir);
  EXPECT_EQ(watched.code, 0);
  EXPECT_NE(watched.out.find("\"progress\""), std::string::npos);
  EXPECT_EQ(cli(server + "cancel " + id, dir).code, 6) << "already finished";
  test_support::remove_dir(dir);
}
