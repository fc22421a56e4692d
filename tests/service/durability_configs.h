// Session configs the durability tests share: between them they use every
// part of a session's dynamic state.

#ifndef EDDY_TESTS_SERVICE_DURABILITY_CONFIGS_H_
#define EDDY_TESTS_SERVICE_DURABILITY_CONFIGS_H_

#include "eddy/v1/sessions.pb.h"

namespace eddy::testing {

// 2D double-precision inertial particles (velocities) under gravity, with a
// lifetime shorter than the tests' runs (ages, respawn generations) in a
// respawning domain: 1500 of them, symplectic Euler.
inline v1::SessionConfig Inertial2Config(v1::RunState state, double rate) {
  v1::SessionConfig c;
  c.mutable_field()->set_dimension(2);
  c.set_particle_count(1500);
  c.set_dynamics(v1::DYNAMICS_INERTIAL);
  c.set_integrator(v1::INTEGRATOR_SYMPLECTIC_EULER);
  c.mutable_gravity()->set_y(-0.3);
  c.set_lifetime(0.15);
  c.set_precision(v1::PRECISION_DOUBLE);
  c.set_domain(v1::DOMAIN_POLICY_RESPAWN);
  c.set_run_state(state);
  c.set_target_rate(rate);
  return c;
}

}  // namespace eddy::testing

#endif  // EDDY_TESTS_SERVICE_DURABILITY_CONFIGS_H_
