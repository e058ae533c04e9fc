#include "client.hpp"

#include <grpcpp/generic/generic_stub.h>

#include <chrono>
#include <fstream>
#include <future>

namespace debris::client {

namespace {

constexpr auto unary_deadline = std::chrono::seconds(30);
constexpr int max_message_bytes = 64 << 20;

void check(const grpc::Status& status) {
  if (!status.ok()) throw ClientError(status.error_code(), status.error_message());
}

}  // namespace

Client::Client(const std::string& address, Connection connection)
    : token_(std::move(connection.token)) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(max_message_bytes);
  args.SetMaxSendMessageSize(max_message_bytes);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!connection.ca_pem.empty()) {
    grpc::SslCredentialsOptions tls;
    tls.pem_root_certs = connection.ca_pem;
    tls.pem_cert_chain = connection.client_cert_pem;
    tls.pem_private_key = connection.client_key_pem;
    credentials = grpc::SslCredentials(tls);
  }
  channel_ = grpc::CreateCustomChannel(address, credentials, args);
  stub_ = v1::SimulationService::NewStub(channel_);
}

std::unique_ptr<grpc::ClientContext> Client::context(bool unary) const {
  auto context = std::make_unique<grpc::ClientContext>();
  if (unary) context->set_deadline(std::chrono::system_clock::now() + unary_deadline);
  if (!token_.empty()) context->AddMetadata("authorization", "Bearer " + token_);
  return context;
}

v1::Run Client::submit(const v1::Scenario& scenario) {
  v1::SubmitRunRequest request;
  *request.mutable_scenario() = scenario;
  v1::Run run;
  check(stub_->SubmitRun(context().get(), request, &run));
  return run;
}

v1::ValidateScenarioResponse Client::validate(const v1::Scenario& scenario) {
  v1::ValidateScenarioRequest request;
  *request.mutable_scenario() = scenario;
  v1::ValidateScenarioResponse response;
  check(stub_->ValidateScenario(context().get(), request, &response));
  return response;
}

v1::Run Client::get(const std::string& id) {
  v1::GetRunRequest request;
  request.set_id(id);
  v1::Run run;
  check(stub_->GetRun(context().get(), request, &run));
  return run;
}

std::vector<v1::Run> Client::list(v1::RunState state, int page_size) {
  std::vector<v1::Run> runs;
  v1::ListRunsRequest request;
  request.set_state(state);
  request.set_page_size(page_size);
  do {
    v1::ListRunsResponse response;
    check(stub_->ListRuns(context().get(), request, &response));
    runs.insert(runs.end(), response.runs().begin(), response.runs().end());
    request.set_page_token(response.next_page_token());
  } while (!request.page_token().empty());
  return runs;
}

v1::Run Client::cancel(const std::string& id) {
  v1::CancelRunRequest request;
  request.set_id(id);
  v1::Run run;
  check(stub_->CancelRun(context().get(), request, &run));
  return run;
}

void Client::remove(const std::string& id) {
  v1::DeleteRunRequest request;
  request.set_id(id);
  v1::DeleteRunResponse response;
  check(stub_->DeleteRun(context().get(), request, &response));
}

long Client::watch(const std::string& id, long after_seq,
                   const std::function<bool(const v1::RunEvent&)>& on_event) {
  const auto context = this->context(false);
  v1::WatchRunRequest request;
  request.set_id(id);
  request.set_after_seq(after_seq);
  auto reader = stub_->WatchRun(context.get(), request);
  v1::RunEvent event;
  long last = after_seq;
  while (reader->Read(&event)) {
    if (event.seq() > 0) last = event.seq();
    if (!on_event(event)) {
      context->TryCancel();
      reader->Finish();
      return last;
    }
  }
  check(reader->Finish());
  return last;
}

Snapshot Client::read_snapshot(const std::string& id, int index,
                               const std::vector<std::string>& fields, int chunk_values) {
  const auto context = this->context(false);
  v1::ReadSnapshotRequest request;
  request.set_id(id);
  request.set_index(index);
  request.set_chunk_values(chunk_values);
  for (const auto& f : fields) request.add_fields(f);
  auto reader = stub_->ReadSnapshot(context.get(), request);
  Snapshot snapshot;
  v1::FieldChunk chunk;
  while (reader->Read(&chunk)) {
    if (snapshot.fields.empty() || snapshot.fields.back().name != chunk.field()) {
      snapshot.fields.push_back({chunk.field(), {}, {}});
      snapshot.index = chunk.index();
      snapshot.sim_time = chunk.sim_time();
      snapshot.shape.assign(chunk.shape().begin(), chunk.shape().end());
      snapshot.shapes.push_back(snapshot.shape);
    }
    auto& values = snapshot.fields.back().values;
    if (static_cast<long>(values.size()) != chunk.offset())
      throw ClientError(grpc::StatusCode::DATA_LOSS, "snapshot chunks out of order");
    values.insert(values.end(), chunk.values().begin(), chunk.values().end());
  }
  check(reader->Finish());
  return snapshot;
}

long Client::download_result(const std::string& id, const std::filesystem::path& path) {
  const auto context = this->context(false);
  v1::ReadResultFileRequest request;
  request.set_id(id);
  auto reader = stub_->ReadResultFile(context.get(), request);
  auto tmp = path;
  tmp += ".part";
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) throw ClientError(grpc::StatusCode::INVALID_ARGUMENT, "cannot write " + tmp.string());
  v1::FileChunk chunk;
  long written = 0, total = 0;
  while (reader->Read(&chunk)) {
    if (chunk.offset() != written)
      throw ClientError(grpc::StatusCode::DATA_LOSS, "result chunks out of order");
    out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
    written += static_cast<long>(chunk.data().size());
    total = chunk.total_size();
  }
  out.close();
  const auto status = reader->Finish();
  if (!status.ok() || written != total || !out) {
    std::filesystem::remove(tmp);
    check(status);
    throw ClientError(grpc::StatusCode::DATA_LOSS, "result file incomplete");
  }
  std::filesystem::rename(tmp, path);
  return written;
}

bool Client::serving() {
  grpc::GenericStub stub(channel_);
  // grpc.health.v1.HealthCheckRequest{service: ""} is the empty message.
  grpc::Slice empty("");
  grpc::ByteBuffer request(&empty, 1), response;
  const auto context = this->context();
  std::promise<grpc::Status> done;
  stub.UnaryCall(context.get(), "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request,
                 &response, [&](grpc::Status s) { done.set_value(s); });
  check(done.get_future().get());
  std::vector<grpc::Slice> slices;
  if (!response.Dump(&slices).ok()) return false;
  std::string bytes;
  for (const auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  // HealthCheckResponse{status: SERVING (1)}: field 1, varint, value 1.
  return bytes == std::string("\x08\x01", 2);
}

}  // namespace debris::client
