#include "daemon.hpp"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <omp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace debris::server {

namespace {
std::string read_pem(const std::filesystem::path& path, const char* option) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in || text.str().find("-----BEGIN") == std::string::npos)
    throw std::invalid_argument(std::string(option) + ": cannot read a PEM file at " +
                                path.string());
  return text.str();
}

// 127.0.0.1 (or any 127.x), [::1], localhost.
bool is_loopback(const std::string& listen) {
  const auto host = listen.substr(0, listen.rfind(':'));
  return host == "localhost" || host == "[::1]" || host.starts_with("127.");
}

}  // namespace

std::shared_ptr<grpc::ServerCredentials> server_credentials(const DaemonConfig& config) {
  if (config.tls_cert.empty() != config.tls_key.empty())
    throw std::invalid_argument("--tls-cert and --tls-key: give both or neither");
  if (config.tls_cert.empty()) {
    if (!config.tls_client_ca.empty())
      throw std::invalid_argument("--tls-client-ca: needs --tls-cert and --tls-key");
    if (!is_loopback(config.listen))
      throw std::invalid_argument("--listen " + config.listen +
                                  ": a non-loopback address needs TLS (--tls-cert and --tls-key)");
    return grpc::InsecureServerCredentials();
  }
  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back(
      {read_pem(config.tls_key, "--tls-key"), read_pem(config.tls_cert, "--tls-cert")});
  if (!config.tls_client_ca.empty()) {
    options.pem_root_certs = read_pem(config.tls_client_ca, "--tls-client-ca");
    options.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(options);
}

Daemon::Daemon(DaemonConfig config) : config_(std::move(config)) {
  if (config_.workers < 1) throw std::invalid_argument("--workers: must be at least 1");
  if (config_.threads_per_run < 0) throw std::invalid_argument("--threads-per-run: must be >= 0");
  if (config_.threads_per_run == 0)
    config_.threads_per_run = std::max(1, omp_get_num_procs() / config_.workers);
  if (!config_.tokens_file.empty()) access_.load(config_.tokens_file);
}

Daemon::~Daemon() { shutdown(); }

std::string Daemon::start() {
  std::filesystem::create_directories(config_.data_dir / "runs");
  store_ = std::make_unique<Store>(config_.data_dir / "debris.sqlite");
  for (const auto& run : store_->recover_interrupted(config_.max_attempts))
    spdlog::warn("run {} was running when the daemon stopped: {} ({})", run.id(),
                 v1::RunState_Name(run.state()), run.message());
  manager_ = std::make_unique<RunManager>(*store_, config_.data_dir / "runs", config_.workers,
                                          config_.threads_per_run, config_.limits.max_wall_seconds,
                                          config_.delete_finished_after);
  service_ = std::make_unique<SimulationServiceImpl>(*manager_, access_, config_.limits);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config_.listen, server_credentials(config_), &port);
  int local_port = 0;
  if (!config_.local_listen.empty()) {
    if (!is_loopback(config_.local_listen))
      throw std::invalid_argument("--local-listen " + config_.local_listen +
                                  ": must be a loopback address (it is plain)");
    builder.AddListeningPort(config_.local_listen, grpc::InsecureServerCredentials(), &local_port);
  }
  builder.SetMaxReceiveMessageSize(config_.max_request_bytes);
  builder.RegisterService(service_.get());
  server_ = builder.BuildAndStart();
  if (!server_ || port == 0) throw std::runtime_error("cannot listen on " + config_.listen);
  if (!config_.local_listen.empty() && local_port == 0)
    throw std::runtime_error("cannot listen on " + config_.local_listen);
  manager_->start();
  if (!config_.metrics_listen.empty()) {
    metrics_ = std::make_unique<MetricsServer>(
        config_.metrics_listen, [this] { return prometheus_text(*store_, manager_->metrics()); });
    const auto file = config_.data_dir / "debrisd.metrics.address";
    std::ofstream(file.string() + ".tmp") << metrics_->address() << '\n';
    std::filesystem::rename(file.string() + ".tmp", file);
    spdlog::info("metrics on http://{}/metrics", metrics_->address());
  }
  const auto host = config_.listen.substr(0, config_.listen.rfind(':'));
  return host + ":" + std::to_string(port);
}

void Daemon::reload_tokens() {
  if (config_.tokens_file.empty()) return;
  try {
    access_.load(config_.tokens_file);
    spdlog::info("tokens read again from {}", config_.tokens_file.string());
  } catch (const std::exception& e) {
    spdlog::error("tokens not reloaded, the previous ones stay: {}", e.what());
  }
}

void Daemon::wait() {
  if (server_) server_->Wait();
}

void Daemon::shutdown() {
  if (!server_ || stopped_.exchange(true)) return;
  spdlog::info("shutting down");
  // Workers first: running runs are queued again; then the open streams see the final events.
  manager_->stop();
  metrics_.reset();
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
}

}  // namespace debris::server
