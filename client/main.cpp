// debris: the command line of the debris simulation service.
#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "client.hpp"
#include "debris/core/error.hpp"
#include "debris/io/result_file.hpp"
#include "debris/runtime/events.hpp"
#include "debris/scenario/build.hpp"
#include "debris/scenario/load.hpp"
#include "debris/scenario/validate.hpp"
#include "progress_bar.hpp"

namespace {

using namespace debris;

// Exit codes scripts can rely on (documented in the README).
enum Exit : int {
  ok = 0,
  error = 1,
  invalid_input = 2,
  not_found = 3,
  run_failed = 4,
  cannot_connect = 5,
  conflict = 6,
  not_authorised = 7,
};

std::string env_or(const char* name) {
  const char* value = std::getenv(name);
  return value ? value : "";
}

// The whole file; a client::ClientError (INVALID_ARGUMENT) naming the option if unreadable.
std::string read_text(const std::string& path, const char* option) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in)
    throw client::ClientError(grpc::StatusCode::INVALID_ARGUMENT,
                              std::string(option) + ": cannot read " + path);
  return text.str();
}

// Without leading and trailing white space (a token file ends with a newline).
std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n"), e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

int exit_code(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::INVALID_ARGUMENT:
      return invalid_input;
    case grpc::StatusCode::NOT_FOUND:
      return not_found;
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return cannot_connect;
    case grpc::StatusCode::FAILED_PRECONDITION:
      return conflict;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
      return not_authorised;
    default:
      return error;
  }
}

std::string json_of(const google::protobuf::Message& message) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  return json;
}

std::string state_name(v1::RunState state) { return v1::RunState_Name(state); }

int final_exit(const v1::Run& run) { return run.state() == v1::SUCCEEDED ? ok : run_failed; }

struct Options {
  std::string server;
  bool json = false;
};

bool on_terminal() { return isatty(STDOUT_FILENO) != 0; }

// Follows a run to its end, drawing a progress bar (terminal), plain lines, or JSON lines.
int watch(client::Client& c, const std::string& id, const Options& o) {
  const bool terminal = on_terminal() && !o.json;
  v1::Run last_run;
  bool bar_drawn = false;
  auto end_bar = [&] {
    if (bar_drawn) std::cout << '\n';
    bar_drawn = false;
  };
  long after = 0;
  // A broken stream (daemon restart) is resumed from the last event seen, a few times.
  for (int attempt = 0;; ++attempt) {
    try {
      c.watch(id, after, [&](const v1::RunEvent& e) {
        if (e.seq() > 0) after = e.seq();
        if (o.json) {
          std::cout << json_of(e) << std::endl;
        } else if (e.has_progress()) {
          if (terminal) {
            std::cout << '\r' << client::progress_line(e.progress()) << std::flush;
            bar_drawn = true;
          }
        } else if (e.has_state()) {
          end_bar();
          std::cout << id << ": " << state_name(e.state().state())
                    << (e.state().message().empty() ? "" : " (" + e.state().message() + ")")
                    << std::endl;
        } else if (e.has_snapshot() && !terminal) {
          std::cout << id << ": snapshot " << e.snapshot().index()
                    << " at t = " << e.snapshot().sim_time() << " s" << std::endl;
        } else if (e.has_log() && e.log().level() != v1::LogLine::INFO) {
          end_bar();
          std::cout << id << ": " << e.log().text() << std::endl;
        }
        return true;
      });
      break;
    } catch (const client::ClientError& e) {
      if (e.code() != grpc::StatusCode::UNAVAILABLE || attempt >= 10) throw;
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
  }
  end_bar();
  last_run = c.get(id);
  if (!o.json && last_run.state() == v1::SUCCEEDED)
    std::cout << "results: " << last_run.result_dir()
              << "/result.h5 (ParaView: " << last_run.result_dir() << "/result.xdmf)" << std::endl;
  return final_exit(last_run);
}

void print_run(const v1::Run& run, const Options& o) {
  if (o.json) {
    std::cout << json_of(run) << std::endl;
    return;
  }
  std::cout << "id:        " << run.id() << "\nname:      " << run.name()
            << "\nstate:     " << state_name(run.state());
  if (!run.message().empty()) std::cout << "\nmessage:   " << run.message();
  if (run.has_progress()) std::cout << "\nprogress:  " << client::progress_line(run.progress(), 20);
  std::cout << "\nsnapshots: " << run.snapshots() << "\nattempts:  " << run.attempts()
            << "\nresults:   " << run.result_dir() << std::endl;
  for (const auto& d : run.progress().diagnostics())
    std::cout << "  " << d.name() << " = " << d.value() << '\n';
}

// Local mode: the same engine in this process, progress on the terminal.
class TerminalObserver : public runtime::RunObserver {
 public:
  explicit TerminalObserver(bool json) : json_(json), terminal_(on_terminal()) {}
  void on_progress(const runtime::ProgressReport& p) override {
    const auto progress = runtime::to_proto(p);
    if (json_)
      std::cout << json_of(progress) << std::endl;
    else if (terminal_)
      std::cout << '\r' << client::progress_line(progress) << std::flush;
  }
  void on_log(runtime::LogLevel, const std::string& text) override {
    if (!json_) std::cerr << text << std::endl;
  }

 private:
  bool json_;
  bool terminal_;
};

// Writes the gauges of a result file as CSV to `out` (atomically: a new file renamed).
void write_gauges_csv(const std::filesystem::path& result, const std::filesystem::path& out) {
  io::write_atomically(out, io::gauges_csv(result));
}

int run_local(const std::string& file, const std::string& out_dir, bool gauges, const Options& o) {
  const auto scenario = scenario::load_scenario_file(file);
  scenario::require_valid(scenario);
  TerminalObserver observer(o.json);
  std::stop_source never;
  try {
    runtime::run_scenario(scenario, out_dir, "local", observer, never.get_token());
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::exception& e) {
    std::cerr << (on_terminal() ? "\n" : "") << "run failed: " << e.what() << std::endl;
    return run_failed;
  }
  if (gauges)
    write_gauges_csv(std::filesystem::path(out_dir) / "result.h5",
                     std::filesystem::path(out_dir) / "gauges.csv");
  if (!o.json)
    std::cout << (on_terminal() ? "\n" : "") << "results: " << out_dir << "/result.h5"
              << (gauges ? ", " + out_dir + "/gauges.csv" : "") << std::endl;
  return ok;
}

int validate_local(const std::string& file, const Options& o) {
  const auto scenario = scenario::load_scenario_file(file);
  auto errors = scenario::check_scenario(scenario);
  if (o.json) {
    v1::ValidateScenarioResponse response;
    response.set_valid(errors.empty());
    for (const auto& e : errors) {
      auto* f = response.add_errors();
      f->set_field(e.field);
      f->set_reason(e.reason);
    }
    if (errors.empty()) response.set_summary(scenario::describe_scenario(scenario));
    std::cout << json_of(response) << std::endl;
  } else if (errors.empty()) {
    std::cout << file << ": valid (" << scenario::describe_scenario(scenario) << ")" << std::endl;
  } else {
    for (const auto& e : errors) std::cerr << file << ": " << describe({e}) << std::endl;
  }
  return errors.empty() ? ok : invalid_input;
}

int fetch(client::Client& c, const std::string& id, const std::string& out, int snapshot,
          const std::vector<std::string>& fields, bool gauges, const Options& o) {
  if (gauges) {
    // The gauges come with result.h5: download it beside `out`, convert, remove it.
    const auto result = std::filesystem::path(out + ".result.h5");
    c.download_result(id, result.string());
    write_gauges_csv(result, out);
    std::filesystem::remove(result);
    if (!o.json) std::cout << out << ": gauges of " << id << " (CSV)\n";
    return ok;
  }
  if (snapshot < -1) {
    const long bytes = c.download_result(id, out);
    if (!o.json) std::cout << out << ": " << bytes << " bytes (result.h5 of " << id << ")\n";
    return ok;
  }
  const auto snap = c.read_snapshot(id, snapshot, fields);
  io::write_snapshot_file(out, snap.index, snap.sim_time, snap.fields, snap.shapes);
  if (!o.json)
    std::cout << out << ": snapshot " << snap.index << " at t = " << snap.sim_time << " s, "
              << snap.fields.size() << " fields\n";
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"debris: submit, watch and fetch debris-flow simulations"};
  app.set_version_flag("--version", std::string("debris ") + DEBRIS_VERSION);
  app.require_subcommand(1);
  Options o;
  const char* env = std::getenv("DEBRIS_SERVER");
  o.server = env && *env ? env : "127.0.0.1:50051";
  app.add_option("--server", o.server, "Daemon address (or the environment variable DEBRIS_SERVER)")
      ->capture_default_str();
  app.add_flag("--json", o.json, "Machine-readable output: one JSON object per line");
  // The token comes from the environment or a file, never from the command line (which other
  // users of the machine can see in the process list).
  std::string token_file = env_or("DEBRIS_TOKEN_FILE"), ca_cert = env_or("DEBRIS_CA_CERT"),
              client_cert = env_or("DEBRIS_CLIENT_CERT"), client_key = env_or("DEBRIS_CLIENT_KEY");
  app.add_option("--token-file", token_file,
                 "File holding the bearer token (or DEBRIS_TOKEN_FILE; or the token itself in "
                 "DEBRIS_TOKEN)");
  app.add_option("--ca-cert", ca_cert,
                 "CA certificate (PEM) of a TLS daemon (or DEBRIS_CA_CERT); none: plain");
  app.add_option("--client-cert", client_cert,
                 "Client certificate (PEM) for mutual TLS (or DEBRIS_CLIENT_CERT)");
  app.add_option("--client-key", client_key,
                 "Client private key (PEM) for mutual TLS (or DEBRIS_CLIENT_KEY)");

  std::string file, id, out, state;
  bool follow = false;
  int snapshot = -2;
  std::vector<std::string> fields;

  auto* submit = app.add_subcommand("submit", "Validate and queue a scenario file");
  submit->add_option("FILE", file, "Scenario (.json or text format)")->required();
  submit->add_flag("--watch", follow, "Follow the run to its end");
  auto* validate = app.add_subcommand("validate", "Check a scenario file without running it");
  validate->add_option("FILE", file)->required();
  auto* list = app.add_subcommand("list", "List runs in submission order");
  list->add_option("--state", state, "QUEUED, RUNNING, SUCCEEDED, FAILED or CANCELLED");
  auto* get = app.add_subcommand("get", "Show one run");
  get->add_option("ID", id)->required();
  auto* watch_cmd = app.add_subcommand("watch", "Follow a run: progress bar, or JSON lines");
  watch_cmd->add_option("ID", id)->required();
  auto* cancel = app.add_subcommand("cancel", "Cancel a queued or running run");
  cancel->add_option("ID", id)->required();
  auto* remove = app.add_subcommand("delete", "Delete a finished run and its results");
  remove->add_option("ID", id)->required();
  auto* fetch_cmd = app.add_subcommand("fetch", "Download result.h5, or one snapshot");
  fetch_cmd->add_option("ID", id)->required();
  fetch_cmd->add_option("-o,--output", out, "Output file")->required();
  fetch_cmd->add_option("--snapshot", snapshot, "Snapshot index (-1: latest) instead of the file");
  fetch_cmd->add_option("--fields", fields, "Fields of the snapshot (default all)")->delimiter(',');
  bool gauges = false;
  fetch_cmd->add_flag("--gauges", gauges, "The gauges (time series) as CSV instead of the file");
  app.add_subcommand("health", "Exit 0 if the daemon answers SERVING (its health service)");
  auto* run = app.add_subcommand("run", "Run a scenario in this process (no daemon)");
  run->add_option("FILE", file)->required();
  run->add_option("-o,--output", out, "Output directory")->required();
  run->add_flag("--gauges-csv", gauges,
                "Also write the gauges as gauges.csv in the output directory");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*validate) return validate_local(file, o);
    if (*run) return run_local(file, out, gauges, o);
    client::Connection connection;
    connection.token = env_or("DEBRIS_TOKEN");
    if (!token_file.empty()) connection.token = trimmed(read_text(token_file, "--token-file"));
    if (!ca_cert.empty()) connection.ca_pem = read_text(ca_cert, "--ca-cert");
    if (!client_cert.empty()) connection.client_cert_pem = read_text(client_cert, "--client-cert");
    if (!client_key.empty()) connection.client_key_pem = read_text(client_key, "--client-key");
    client::Client c(o.server, connection);
    if (app.got_subcommand("health")) {
      const bool up = c.serving();
      std::cout << (up ? "SERVING" : "NOT_SERVING") << std::endl;
      return up ? ok : error;
    }
    if (*submit) {
      const auto scenario = scenario::load_scenario_file(file);
      const auto submitted = c.submit(scenario);
      if (o.json)
        std::cout << json_of(submitted) << std::endl;
      else
        std::cout << submitted.id() << std::endl;
      return follow ? watch(c, submitted.id(), o) : ok;
    }
    if (*list) {
      v1::RunState filter = v1::RUN_STATE_UNSPECIFIED;
      if (!state.empty() && !v1::RunState_Parse(state, &filter)) {
        std::cerr << "--state: unknown state '" << state << "'" << std::endl;
        return invalid_input;
      }
      for (const auto& r : c.list(filter)) {
        if (o.json)
          std::cout << json_of(r) << std::endl;
        else
          std::cout << r.id() << "  " << state_name(r.state()) << "  " << r.name() << "  "
                    << (r.has_progress() ? client::progress_line(r.progress(), 10) : "")
                    << std::endl;
      }
      return ok;
    }
    if (*get) {
      print_run(c.get(id), o);
      return ok;
    }
    if (*watch_cmd) return watch(c, id, o);
    if (*cancel) {
      c.cancel(id);
      // Wait for the run to stop (it does so at its next step).
      auto r = c.get(id);
      for (int i = 0; i < 300 && !(r.state() == v1::CANCELLED || r.state() == v1::FAILED ||
                                   r.state() == v1::SUCCEEDED);
           ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        r = c.get(id);
      }
      print_run(r, o);
      return ok;
    }
    if (*remove) {
      c.remove(id);
      if (!o.json) std::cout << id << ": deleted" << std::endl;
      return ok;
    }
    if (*fetch_cmd) return fetch(c, id, out, snapshot, fields, gauges, o);
  } catch (const ScenarioError& e) {
    for (const auto& fe : e.errors())
      std::cerr << (file.empty() ? "" : file + ": ") << describe({fe}) << std::endl;
    return invalid_input;
  } catch (const client::ClientError& e) {
    const int code = exit_code(e.code());
    std::cerr << "debris: " << (code == cannot_connect ? "cannot reach " + o.server + ": " : "")
              << e.what() << std::endl;
    return code;
  } catch (const std::exception& e) {
    std::cerr << "debris: " << e.what() << std::endl;
    return error;
  }
  return error;
}
