// debrisd: the debris simulation daemon.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <fstream>
#include <iostream>
#include <thread>

#include "daemon.hpp"
#include "logging.hpp"

int main(int argc, char** argv) {
  debris::server::DaemonConfig config;
  CLI::App app{"debrisd: runs debris-flow simulations queued over gRPC"};
  app.set_version_flag("--version", std::string("debrisd ") + DEBRIS_VERSION);
  app.set_config("--config", "", "TOML or INI file with any of the options below");
  app.add_option("--data", config.data_dir, "Data directory (store and run folders)")
      ->capture_default_str();
  app.add_option("--listen", config.listen, "Address to listen on (port 0: any free port)")
      ->capture_default_str();
  app.add_option("--local-listen", config.local_listen,
                 "Also a plain loopback port, for local tools beside a TLS --listen");
  app.add_option("--workers", config.workers, "Runs executed at once")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--threads-per-run", config.threads_per_run,
                 "OpenMP threads of each run (0: cores / workers)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--tokens", config.tokens_file,
                 "Tokens file: lines '<user> <role> <sha256 hex of the token>', role user or "
                 "admin (default: none, every caller is the admin)");
  app.add_option("--tls-cert", config.tls_cert, "Server certificate chain (PEM) for TLS");
  app.add_option("--tls-key", config.tls_key, "Server private key (PEM) for TLS");
  app.add_option("--tls-client-ca", config.tls_client_ca,
                 "CA (PEM) whose client certificates are required (mutual TLS)");
  auto& limits = config.limits;
  const auto limit = [&](const char* name, auto& value, const char* what) {
    app.add_option(name, value, what)->check(CLI::NonNegativeNumber)->capture_default_str();
  };
  limit("--max-points", limits.max_points,
        "Largest run accepted: fluid particles and boulders, cells or SMPM nodes (0: no limit)");
  limit("--max-sim-time", limits.max_sim_time, "Largest end_time accepted, s (0: no limit)");
  limit("--max-output-bytes", limits.max_output_bytes,
        "Largest estimated result.h5 accepted, bytes (0: no limit)");
  limit("--max-wall-time", limits.max_wall_seconds,
        "A run running longer is stopped and FAILED, results kept, s (0: no limit)");
  limit("--max-runs-per-user", limits.max_active_runs,
        "Queued and running runs per user (0: no limit)");
  limit("--delete-finished-after", config.delete_finished_after,
        "Remove finished runs this long after they finished, s (0: keep them)");
  app.add_option("--max-request-bytes", config.max_request_bytes, "Largest request accepted")
      ->check(CLI::Range(1 << 16, 1 << 30))
      ->capture_default_str();
  app.add_option("--metrics-listen", config.metrics_listen,
                 "Serve Prometheus metrics over HTTP at IPV4:PORT/metrics (default: off)");
  std::string log_format = "text";
  app.add_option("--log-format", log_format,
                 "Log lines: text, or json (one object per line with time, level, run, message)")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  std::string address_file;
  app.add_option("--address-file", address_file,
                 "Write the bound address here once listening (default DATA/debrisd.address)");
  CLI11_PARSE(app, argc, argv);
  debris::server::configure_logging(log_format == "json" ? debris::server::LogFormat::json
                                                         : debris::server::LogFormat::text);

  // SIGTERM and SIGINT are taken by a thread of their own, which stops the daemon cleanly.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  // A file over the size limit (RLIMIT_FSIZE) is a failed write, not the daemon's death.
  std::signal(SIGXFSZ, SIG_IGN);

  try {
    debris::server::Daemon daemon(config);
    // A previous daemon's address file is not this one's: gone until this one listens.
    if (address_file.empty()) address_file = (config.data_dir / "debrisd.address").string();
    std::error_code ignored;  // an unusable --data is reported by start(), naming the reason
    std::filesystem::remove(address_file, ignored);
    const auto address = daemon.start();
    {
      std::ofstream out(address_file + ".tmp");
      out << address << '\n';
    }
    std::filesystem::rename(address_file + ".tmp", address_file);
    spdlog::info(
        "debrisd {} listening on {} (data {}, {} workers x {} threads)", DEBRIS_VERSION, address,
        config.data_dir.string(), config.workers,
        config.threads_per_run == 0 ? std::string("auto") : std::to_string(config.threads_per_run));
    std::thread waiter([&] {
      for (;;) {
        int signal = 0;
        sigwait(&signals, &signal);
        if (signal == SIGHUP) {  // the operator changed the tokens file
          daemon.reload_tokens();
          continue;
        }
        spdlog::info("signal {} received", signal);
        daemon.shutdown();
        return;
      }
    });
    daemon.wait();
    waiter.join();
  } catch (const std::exception& e) {
    spdlog::error("debrisd: {}", e.what());
    return 1;
  }
  return 0;
}
