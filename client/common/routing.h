// Where a client sends its calls when eddyd runs as several replicas.
//
// A session is owned by one replica. With `eddyd --replica=NAME` its id is
// "NAME/s-<12 hex>", so the id alone names the owner; under a Kubernetes
// StatefulSet NAME is the pod name, reachable as NAME.<headless service>.
// Stateless calls (sampling, LIC, studies, health) may go to any replica.
//
//   SessionTarget("eddyd.sim.svc:50051", "eddyd-1/s-0123456789ab")
//       == "eddyd-1.eddyd.sim.svc:50051"
//   SessionTarget("127.0.0.1:50051", "eddyd-1/s-...") == "127.0.0.1:50051"
//   StatelessTarget("eddyd.sim.svc:50051") == "dns:///eddyd.sim.svc:50051"

#ifndef EDDY_CLIENT_COMMON_ROUTING_H_
#define EDDY_CLIENT_COMMON_ROUTING_H_

#include <string>

namespace eddy::client {

// True for "localhost", IPv4 literals and bracketed or bare IPv6 literals.
bool IsLiteralHost(const std::string& host);

// The address for calls about session `id`: if the id names a replica and
// `server` is "HOST:PORT" with HOST a DNS name, "REPLICA.HOST:PORT";
// otherwise `server` unchanged (one server, or an explicit address).
std::string SessionTarget(const std::string& server, const std::string& id);

// The target for stateless calls: "dns:///HOST:PORT" when HOST is a DNS name,
// so a round_robin channel spreads calls over every address it resolves to
// (every replica behind a headless Service); otherwise `server` unchanged.
std::string StatelessTarget(const std::string& server);

}  // namespace eddy::client

#endif  // EDDY_CLIENT_COMMON_ROUTING_H_
