#include "daemon.hpp"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <omp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

namespace debris::server {

namespace {
constexpr int max_message_bytes = 64 << 20;  // scenarios with inlined rasters
}

Daemon::Daemon(DaemonConfig config) : config_(std::move(config)) {
  if (config_.workers < 1) throw std::invalid_argument("--workers: must be at least 1");
  if (config_.threads_per_run < 0) throw std::invalid_argument("--threads-per-run: must be >= 0");
  if (config_.threads_per_run == 0)
    config_.threads_per_run = std::max(1, omp_get_num_procs() / config_.workers);
}

Daemon::~Daemon() { shutdown(); }

std::string Daemon::start() {
  std::filesystem::create_directories(config_.data_dir / "runs");
  store_ = std::make_unique<Store>(config_.data_dir / "debris.sqlite");
  for (const auto& run : store_->recover_interrupted(config_.max_attempts))
    spdlog::warn("run {} was running when the daemon stopped: {} ({})", run.id(),
                 v1::RunState_Name(run.state()), run.message());
  manager_ = std::make_unique<RunManager>(*store_, config_.data_dir / "runs", config_.workers,
                                          config_.threads_per_run);
  service_ = std::make_unique<SimulationServiceImpl>(*manager_);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config_.listen, grpc::InsecureServerCredentials(), &port);
  builder.SetMaxReceiveMessageSize(max_message_bytes);
  builder.RegisterService(service_.get());
  server_ = builder.BuildAndStart();
  if (!server_ || port == 0) throw std::runtime_error("cannot listen on " + config_.listen);
  manager_->start();
  const auto host = config_.listen.substr(0, config_.listen.rfind(':'));
  return host + ":" + std::to_string(port);
}

void Daemon::wait() {
  if (server_) server_->Wait();
}

void Daemon::shutdown() {
  if (!server_ || stopped_.exchange(true)) return;
  spdlog::info("shutting down");
  // Workers first: running runs are queued again; then the open streams see the final events.
  manager_->stop();
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
}

}  // namespace debris::server
