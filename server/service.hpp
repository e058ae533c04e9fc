#pragma once
// SimulationService: the v1 gRPC API over the store and the run manager. Every call is
// authenticated (access.hpp); a user sees only the runs they submitted, an admin all of them.
#include <mutex>

#include "access.hpp"
#include "debris/v1/service.grpc.pb.h"
#include "limits.hpp"
#include "run_manager.hpp"

namespace debris::server {

class SimulationServiceImpl final : public v1::SimulationService::Service {
 public:
  SimulationServiceImpl(RunManager& manager, const AccessControl& access, const Limits& limits)
      : manager_(manager), access_(access), limits_(limits) {}

  grpc::Status SubmitRun(grpc::ServerContext*, const v1::SubmitRunRequest*, v1::Run*) override;
  grpc::Status ValidateScenario(grpc::ServerContext*, const v1::ValidateScenarioRequest*,
                                v1::ValidateScenarioResponse*) override;
  grpc::Status GetRun(grpc::ServerContext*, const v1::GetRunRequest*, v1::Run*) override;
  grpc::Status ListRuns(grpc::ServerContext*, const v1::ListRunsRequest*,
                        v1::ListRunsResponse*) override;
  grpc::Status CancelRun(grpc::ServerContext*, const v1::CancelRunRequest*, v1::Run*) override;
  grpc::Status DeleteRun(grpc::ServerContext*, const v1::DeleteRunRequest*,
                         v1::DeleteRunResponse*) override;
  grpc::Status WatchRun(grpc::ServerContext*, const v1::WatchRunRequest*,
                        grpc::ServerWriter<v1::RunEvent>*) override;
  grpc::Status ReadSnapshot(grpc::ServerContext*, const v1::ReadSnapshotRequest*,
                            grpc::ServerWriter<v1::FieldChunk>*) override;
  grpc::Status ReadResultFile(grpc::ServerContext*, const v1::ReadResultFileRequest*,
                              grpc::ServerWriter<v1::FileChunk>*) override;

 private:
  // The run if `who` may see it; std::out_of_range ("no run", NOT_FOUND) otherwise, the same
  // answer as for a run that does not exist.
  v1::Run visible_run(const Principal& who, const std::string& id);

  RunManager& manager_;
  const AccessControl& access_;
  const Limits& limits_;
  std::mutex submit_mutex_;
};

}  // namespace debris::server
