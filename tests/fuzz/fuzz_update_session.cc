// UpdateSessionRequest bytes -> SessionManager::Update on a live session
// (a real manager with one simulation worker), then a step and a Get: a
// refused update changes nothing (the session's description is the same),
// an accepted one leaves a session that still steps.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "eddy/v1/sessions.pb.h"
#include "server/service/session_manager.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

// The manager and its session live for the whole run (one per process).
struct World {
  eddy::service::SessionManager manager{eddy::fuzz::CheapLimits(), /*workers=*/1, "fuzz"};
  std::string id;
  World() {
    eddy::v1::SessionConfig config;
    config.set_particle_count(64);
    config.set_run_state(eddy::v1::RUN_STATE_PAUSED);
    const absl::StatusOr<eddy::v1::Session> s = manager.Create(config);
    FUZZ_CHECK(s.ok());
    id = s->id();
  }
};

// The parts of a description an update may change (not the clock's).
std::string Settings(const eddy::v1::Session& s) {
  eddy::v1::Session settings;
  *settings.mutable_config() = s.config();
  settings.set_run_state(s.run_state());
  settings.set_target_rate(s.target_rate());
  std::string bytes;
  FUZZ_CHECK(settings.SerializeToString(&bytes));
  return bytes;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static World* world = new World();  // never destroyed: workers keep running
  eddy::v1::UpdateSessionRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  // Half the inputs address the live session, whatever id they carry.
  if (size % 2 == 0) request.set_id(world->id);
  const absl::StatusOr<eddy::v1::Session> before = world->manager.Get(world->id);
  FUZZ_CHECK(before.ok());
  const absl::StatusOr<eddy::v1::Session> updated = world->manager.Update(request);
  const absl::StatusOr<eddy::v1::Session> after = world->manager.Get(world->id);
  FUZZ_CHECK(after.ok());
  if (!updated.ok()) {
    FUZZ_CHECK(!updated.status().message().empty());
    FUZZ_CHECK(Settings(*after) == Settings(*before));  // nothing changed
    return 0;
  }
  // Keep the session paused (the fuzzer's own steps drive it) and step it.
  eddy::v1::UpdateSessionRequest pause;
  pause.set_id(world->id);
  pause.set_run_state(eddy::v1::RUN_STATE_PAUSED);
  FUZZ_CHECK(world->manager.Update(pause).ok());
  const absl::StatusOr<eddy::v1::Session> stepped =
      world->manager.Step(world->id, 1, absl::Now() + absl::Seconds(30), nullptr);
  FUZZ_CHECK(stepped.ok());
  return 0;
}
