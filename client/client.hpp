#pragma once
// The client library of the debris API, used by the CLI and the service tests.
#include <grpcpp/grpcpp.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "debris/io/mesh.hpp"
#include "debris/v1/service.grpc.pb.h"

namespace debris::client {

// A failed call: the gRPC status code and the server's message.
class ClientError : public std::runtime_error {
 public:
  ClientError(grpc::StatusCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  grpc::StatusCode code() const { return code_; }

 private:
  grpc::StatusCode code_;
};

struct Snapshot {
  int index = 0;
  double sim_time = 0.0;
  std::vector<long> shape;  // of the last field
  std::vector<io::Field> fields;
  std::vector<std::vector<long>> shapes;  // of each field (a vector field has one more)
};

// How to reach the daemon: a bearer token for its tokens file (empty: none), and TLS with the
// CA that signed its certificate (PEM text; empty: plain, loopback daemons only), with the
// client's own certificate and key for mutual TLS.
struct Connection {
  std::string token;
  std::string ca_pem, client_cert_pem, client_key_pem;
};

class Client {
 public:
  // address: host:port; the environment variables are read by the CLI, not here.
  explicit Client(const std::string& address, Connection connection = {});

  v1::Run submit(const v1::Scenario& scenario);
  v1::ValidateScenarioResponse validate(const v1::Scenario& scenario);
  v1::Run get(const std::string& id);
  // Every run (all pages), optionally of one state.
  std::vector<v1::Run> list(v1::RunState state = v1::RUN_STATE_UNSPECIFIED, int page_size = 0);
  v1::Run cancel(const std::string& id);
  void remove(const std::string& id);
  // Streams events until the run ends, on_event returns false, or the stream breaks (then
  // ClientError). Returns the last sequence number seen.
  long watch(const std::string& id, long after_seq,
             const std::function<bool(const v1::RunEvent&)>& on_event);
  // index -1: the latest snapshot; empty fields: all of them.
  Snapshot read_snapshot(const std::string& id, int index, const std::vector<std::string>& fields,
                         int chunk_values = 0);
  // Writes result.h5 to path (through a temporary file); returns the number of bytes.
  long download_result(const std::string& id, const std::filesystem::path& path);
  // The standard gRPC health service's answer for the whole server: SERVING or not (no token
  // needed); throws ClientError when the daemon cannot be reached.
  bool serving();

 private:
  // A context for one call: the token's metadata and, for unary calls, the deadline.
  std::unique_ptr<grpc::ClientContext> context(bool unary = true) const;

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::SimulationService::Stub> stub_;
  std::string token_;
};

}  // namespace debris::client
