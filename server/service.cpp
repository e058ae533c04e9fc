#include "service.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "debris/core/error.hpp"
#include "debris/io/result_file.hpp"
#include "debris/scenario/build.hpp"
#include "debris/scenario/validate.hpp"

namespace debris::server {

namespace {

using grpc::Status;
using grpc::StatusCode;

constexpr int default_page = 100;
constexpr int max_page = 1000;
constexpr int default_chunk_values = 65536;
constexpr size_t file_chunk_bytes = 1 << 20;

// Every problem with the scenario, from validation and from building its initial state.
std::vector<FieldError> scenario_errors(const v1::Scenario& scenario) {
  return scenario::check_scenario(scenario);
}

// Authenticates the caller and runs the RPC body with it, translating exceptions into status
// codes the same way for every RPC.
template <typename Body>
Status guarded(const char* rpc, const AccessControl& access, const grpc::ServerContext* context,
               Body&& body) {
  try {
    const auto who = access.authenticate(*context);
    if (!who)
      return {StatusCode::UNAUTHENTICATED,
              "a valid token is required: metadata 'authorization: Bearer <token>'"};
    return body(*who);
  } catch (const std::out_of_range& e) {
    return {StatusCode::NOT_FOUND, e.what()};
  } catch (const std::logic_error& e) {
    return {StatusCode::FAILED_PRECONDITION, e.what()};
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", rpc, e.what());
    return {StatusCode::INTERNAL, std::string(rpc) + ": " + e.what()};
  }
}

// A run as the API answers it: with the daemon's version.
v1::Run& stamped(v1::Run& run) {
  run.set_daemon_version(DEBRIS_VERSION);
  return run;
}

}  // namespace

v1::Run SimulationServiceImpl::visible_run(const Principal& who, const std::string& id) {
  auto run = manager_.store().get_run(id);
  if (!run || !AccessControl::may_access(who, run->owner()))
    throw std::out_of_range("no run '" + id + "'");
  return *run;
}

Status SimulationServiceImpl::SubmitRun(grpc::ServerContext* context,
                                        const v1::SubmitRunRequest* request, v1::Run* response) {
  return guarded("SubmitRun", access_, context, [&](const Principal& who) {
    const auto errors = scenario_errors(request->scenario());
    if (!errors.empty()) return Status(StatusCode::INVALID_ARGUMENT, describe(errors));
    // The operator's limits (RESOURCE_EXHAUSTED naming the limit and the value).
    const auto exceeded = exceeded_limit(limits_, request->scenario());
    if (!exceeded.empty()) return Status(StatusCode::RESOURCE_EXHAUSTED, "limit " + exceeded);
    // The count and the submission under one lock, so that parallel submits cannot pass the cap.
    std::lock_guard lock(submit_mutex_);
    if (limits_.max_active_runs > 0) {
      const long active = manager_.store().count_active(who.user);
      if (active >= limits_.max_active_runs)
        return Status(StatusCode::RESOURCE_EXHAUSTED,
                      "limit --max-runs-per-user " + std::to_string(limits_.max_active_runs) +
                          ": " + (who.user.empty() ? "you have " : who.user + " has ") +
                          std::to_string(active) + " queued or running");
    }
    *response = manager_.submit(request->scenario(), who.user);
    stamped(*response);
    return Status::OK;
  });
}

Status SimulationServiceImpl::ValidateScenario(grpc::ServerContext* context,
                                               const v1::ValidateScenarioRequest* request,
                                               v1::ValidateScenarioResponse* response) {
  return guarded("ValidateScenario", access_, context, [&](const Principal&) {
    for (const auto& e : scenario_errors(request->scenario())) {
      auto* error = response->add_errors();
      error->set_field(e.field);
      error->set_reason(e.reason);
    }
    response->set_valid(response->errors_size() == 0);
    if (response->valid()) response->set_summary(scenario::describe_scenario(request->scenario()));
    return Status::OK;
  });
}

Status SimulationServiceImpl::GetRun(grpc::ServerContext* context, const v1::GetRunRequest* request,
                                     v1::Run* response) {
  return guarded("GetRun", access_, context, [&](const Principal& who) {
    *response = visible_run(who, request->id());
    stamped(*response);
    return Status::OK;
  });
}

Status SimulationServiceImpl::ListRuns(grpc::ServerContext* context,
                                       const v1::ListRunsRequest* request,
                                       v1::ListRunsResponse* response) {
  return guarded("ListRuns", access_, context, [&](const Principal& who) {
    if (request->page_size() < 0 || request->page_size() > max_page)
      return Status(StatusCode::INVALID_ARGUMENT,
                    "page_size: must be in [0, " + std::to_string(max_page) + "]");
    long after = 0;
    if (!request->page_token().empty()) {
      try {
        after = std::stol(request->page_token());
      } catch (const std::exception&) {
        return Status(StatusCode::INVALID_ARGUMENT, "page_token: not a token from ListRuns");
      }
    }
    const int limit = request->page_size() == 0 ? default_page : request->page_size();
    long cursor = 0;
    // A user lists their own runs, an admin everyone's.
    auto runs = manager_.store().list_runs(request->state(), after, limit, &cursor,
                                           who.admin ? nullptr : &who.user);
    for (auto& run : runs) {
      run.clear_scenario();
      stamped(run);
      *response->add_runs() = std::move(run);
    }
    if (static_cast<int>(runs.size()) == limit)
      response->set_next_page_token(std::to_string(cursor));
    return Status::OK;
  });
}

Status SimulationServiceImpl::CancelRun(grpc::ServerContext* context,
                                        const v1::CancelRunRequest* request, v1::Run* response) {
  return guarded("CancelRun", access_, context, [&](const Principal& who) {
    visible_run(who, request->id());
    *response = manager_.cancel(request->id());
    stamped(*response);
    return Status::OK;
  });
}

Status SimulationServiceImpl::DeleteRun(grpc::ServerContext* context,
                                        const v1::DeleteRunRequest* request,
                                        v1::DeleteRunResponse*) {
  return guarded("DeleteRun", access_, context, [&](const Principal& who) {
    visible_run(who, request->id());
    manager_.remove(request->id());
    return Status::OK;
  });
}

Status SimulationServiceImpl::WatchRun(grpc::ServerContext* context,
                                       const v1::WatchRunRequest* request,
                                       grpc::ServerWriter<v1::RunEvent>* writer) {
  return guarded("WatchRun", access_, context, [&](const Principal& who) {
    auto& store = manager_.store();
    auto current = visible_run(who, request->id());
    stamped(current);
    v1::RunEvent opening;
    opening.set_seq(0);
    opening.set_time_unix_ms(now_unix_ms());
    *opening.mutable_current() = current;
    if (!writer->Write(opening)) return Status(StatusCode::CANCELLED, "client went away");
    long last = std::max<long>(0, request->after_seq());
    while (!context->IsCancelled()) {
      const auto seen = manager_.version();
      const auto events = store.events_after(request->id(), last, 256);
      for (const auto& event : events) {
        if (!writer->Write(event)) return Status(StatusCode::CANCELLED, "client went away");
        last = event.seq();
      }
      if (!events.empty()) continue;
      const auto run = store.get_run(request->id());
      if (!run) return Status(StatusCode::NOT_FOUND, "run '" + request->id() + "' was deleted");
      if (is_final(run->state()) && run->last_event_seq() <= last) return Status::OK;
      manager_.wait_for_change(seen, std::chrono::milliseconds(500));
    }
    return Status(StatusCode::CANCELLED, "client went away");
  });
}

Status SimulationServiceImpl::ReadSnapshot(grpc::ServerContext* context,
                                           const v1::ReadSnapshotRequest* request,
                                           grpc::ServerWriter<v1::FieldChunk>* writer) {
  return guarded("ReadSnapshot", access_, context, [&](const Principal& who) {
    visible_run(who, request->id());
    const auto path = manager_.run_dir(request->id()) / "result.h5";
    if (!std::filesystem::exists(path))
      throw std::out_of_range("run '" + request->id() + "' has no results yet");
    const auto snapshots = io::list_snapshots(path);
    if (snapshots.empty())
      throw std::out_of_range("run '" + request->id() + "' has no snapshot yet");
    const int index = request->index() < 0 ? snapshots.back().index : request->index();
    if (index >= static_cast<int>(snapshots.size()))
      throw std::out_of_range("run '" + request->id() + "' has no snapshot " +
                              std::to_string(index) + " (it has " +
                              std::to_string(snapshots.size()) + ")");
    const auto& info = snapshots[index];
    std::vector<std::string> names(request->fields().begin(), request->fields().end());
    if (names.empty()) names = info.fields;
    const long chunk = request->chunk_values() > 0 ? request->chunk_values() : default_chunk_values;
    for (const auto& name : names) {
      std::vector<long> shape;
      const auto field = io::read_field(path, index, name, shape);
      const long total = static_cast<long>(field.values.size());
      for (long offset = 0; offset == 0 || offset < total; offset += chunk) {
        if (context->IsCancelled()) return Status(StatusCode::CANCELLED, "client went away");
        v1::FieldChunk out;
        out.set_field(name);
        for (long s : shape) out.add_shape(s);
        out.set_offset(offset);
        out.set_index(index);
        out.set_sim_time(info.time);
        const long end = std::min(total, offset + chunk);
        out.mutable_values()->Add(field.values.begin() + offset, field.values.begin() + end);
        if (!writer->Write(out)) return Status(StatusCode::CANCELLED, "client went away");
        if (total == 0) break;
      }
    }
    return Status::OK;
  });
}

Status SimulationServiceImpl::ReadResultFile(grpc::ServerContext* context,
                                             const v1::ReadResultFileRequest* request,
                                             grpc::ServerWriter<v1::FileChunk>* writer) {
  return guarded("ReadResultFile", access_, context, [&](const Principal& who) {
    visible_run(who, request->id());
    const auto bytes = io::read_file_bytes(manager_.run_dir(request->id()) / "result.h5");
    for (size_t offset = 0; offset == 0 || offset < bytes.size(); offset += file_chunk_bytes) {
      if (context->IsCancelled()) return Status(StatusCode::CANCELLED, "client went away");
      v1::FileChunk chunk;
      chunk.set_offset(static_cast<long>(offset));
      chunk.set_total_size(static_cast<long>(bytes.size()));
      chunk.set_data(bytes.substr(offset, file_chunk_bytes));
      if (!writer->Write(chunk)) return Status(StatusCode::CANCELLED, "client went away");
      if (bytes.empty()) break;
    }
    return Status::OK;
  });
}

}  // namespace debris::server
