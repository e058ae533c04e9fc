#pragma once
// debrisd assembled: store, run manager and gRPC server with health and reflection.
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>

#include "access.hpp"
#include "limits.hpp"
#include "metrics.hpp"
#include "run_manager.hpp"
#include "service.hpp"
#include "store.hpp"

namespace debris::server {

struct DaemonConfig {
  std::filesystem::path data_dir = "debris-data";
  std::string listen = "127.0.0.1:50051";
  // A second, plain port on loopback for tools on the same machine (a container's health
  // check, beside a TLS --listen); empty: none.
  std::string local_listen;
  int workers = 1;
  int threads_per_run = 0;  // 0: the machine's cores divided among the workers
  int max_attempts = 3;     // starts of one run before a crash marks it FAILED
  // Access control (access.hpp): the tokens file; empty: none, every caller is the admin.
  std::filesystem::path tokens_file;
  // TLS: the server's certificate chain and private key (PEM); with a client CA, clients must
  // present a certificate it signed (mutual TLS). Without TLS the daemon listens on loopback
  // only.
  std::filesystem::path tls_cert, tls_key, tls_client_ca;
  Limits limits;
  double delete_finished_after = 0;  // s; 0: finished runs are kept
  int max_request_bytes = 64 << 20;  // scenarios with inlined rasters
  // The Prometheus endpoint (metrics.hpp), IPV4:PORT; empty: none. Its bound address is
  // written to DATA/debrisd.metrics.address.
  std::string metrics_listen;
};

// The credentials of the listening port for `config` (TLS or, on loopback only, plain);
// throws std::invalid_argument naming the option at fault.
std::shared_ptr<grpc::ServerCredentials> server_credentials(const DaemonConfig& config);

class Daemon {
 public:
  explicit Daemon(DaemonConfig config);
  ~Daemon();
  // Recovers interrupted runs, starts the workers and the server; returns the bound address.
  std::string start();
  // Blocks until shutdown() is called from another thread.
  void wait();
  void shutdown();
  // Reads the tokens file again (SIGHUP); a bad file is logged and the old tokens stay.
  void reload_tokens();

 private:
  DaemonConfig config_;
  AccessControl access_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<RunManager> manager_;
  std::unique_ptr<SimulationServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<MetricsServer> metrics_;
  std::atomic<bool> stopped_{false};
};

}  // namespace debris::server
