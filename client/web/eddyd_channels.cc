#include "client/web/eddyd_channels.h"

#include <utility>

#include "client/common/routing.h"
#include "grpcpp/support/channel_arguments.h"

namespace eddy::web {

EddydChannels::EddydChannels(std::string server, client::ChannelSecurity security)
    : server_(std::move(server)), security_(std::move(security)) {}

std::shared_ptr<grpc::Channel> EddydChannels::ForSession(const std::string& id) {
  return Get(client::SessionTarget(server_, id));
}

std::shared_ptr<grpc::Channel> EddydChannels::Stateless() { return Get(server_); }

std::shared_ptr<grpc::Channel> EddydChannels::Get(const std::string& target) {
  absl::MutexLock lock(&mu_);
  std::shared_ptr<grpc::Channel>& channel = channels_[target];
  if (channel == nullptr) {
    grpc::ChannelArguments args;
    // gRPC's default receive limit (4 MiB) is enough: streams come in
    // 1 MiB chunks (watch_hub.cc).
    // gRPC's reconnect backoff would grow to 120 s; browsers retry within 5 s.
    args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 250);
    args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 250);
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 5000);
    channel = client::MakeChannel(target, security_, args);
  }
  return channel;
}

}  // namespace eddy::web
