// EddydChannels: eddy-web's gRPC channels to eddyd, one per target and
// shared by every browser: stateless calls (list, create) go to --server,
// session calls to the replica the session id names (routing.h), each with
// the client's TLS and token (channel_security.h).
//
// Thread-safety: every method may be called from any thread.

#ifndef EDDY_CLIENT_WEB_EDDYD_CHANNELS_H_
#define EDDY_CLIENT_WEB_EDDYD_CHANNELS_H_

#include <map>
#include <memory>
#include <string>

#include "absl/synchronization/mutex.h"
#include "client/common/channel_security.h"
#include "grpcpp/channel.h"

namespace eddy::web {

class EddydChannels {
 public:
  EddydChannels(std::string server, client::ChannelSecurity security);

  const std::string& server() const { return server_; }
  // The channel for calls about session `id` (its owner replica).
  std::shared_ptr<grpc::Channel> ForSession(const std::string& id);
  // The channel for calls that any replica answers (ListSessions answers
  // for the replica it reaches; CreateSession creates there).
  std::shared_ptr<grpc::Channel> Stateless();

 private:
  std::shared_ptr<grpc::Channel> Get(const std::string& target);

  const std::string server_;
  const client::ChannelSecurity security_;
  absl::Mutex mu_;
  std::map<std::string, std::shared_ptr<grpc::Channel>> channels_ ABSL_GUARDED_BY(mu_);
};

}  // namespace eddy::web

#endif  // EDDY_CLIENT_WEB_EDDYD_CHANNELS_H_
