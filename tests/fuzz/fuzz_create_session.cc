// CreateSessionRequest bytes -> parse -> SimulationConfigFromProto (the
// whole validation, --max_particles included) -> when valid: the
// simulation is built and stepped, and the config's ToProto converts back
// to the same config (ToProto of that is byte-identical).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "eddy/v1/sessions.pb.h"
#include "server/service/convert_sessions.h"
#include "server/sim/simulation.h"
#include "tests/fuzz/fuzz_support.h"

namespace eddy::fuzz {
namespace {

std::string Canonical(const SimulationConfig& config, const service::RunSettings& run) {
  v1::SessionConfig proto;
  service::ToProto(config, run, &proto);
  std::string bytes;
  FUZZ_CHECK(proto.SerializeToString(&bytes));
  return bytes;
}

}  // namespace
}  // namespace eddy::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eddy;
  v1::CreateSessionRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  const service::ServerLimits limits = fuzz::CheapLimits();
  service::RunSettings run;
  const absl::StatusOr<SimulationConfig> config =
      service::SimulationConfigFromProto(request.config(), limits, &run);
  if (!config.ok()) {
    FUZZ_CHECK(!config.status().message().empty());  // a clear error
    return 0;
  }
  // Round trip: the filled-in config is itself valid and converts to itself.
  const std::string canonical = fuzz::Canonical(*config, run);
  v1::SessionConfig again;
  FUZZ_CHECK(again.ParseFromString(canonical));
  service::RunSettings run2;
  const absl::StatusOr<SimulationConfig> config2 =
      service::SimulationConfigFromProto(again, limits, &run2);
  FUZZ_CHECK(config2.ok());
  FUZZ_CHECK(fuzz::Canonical(*config2, run2) == canonical);
  // The core: build and step it (at most max_particles particles).
  std::unique_ptr<Simulation> sim = Simulation::Create(*config);
  FUZZ_CHECK(sim != nullptr);
  for (int i = 0; i < 3; ++i) sim->Step();
  return 0;
}
