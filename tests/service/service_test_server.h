// A test server for one stateless service (Fields or Studies) on
// 127.0.0.1 at a free port, with a stub on a loopback channel.

#ifndef EDDY_TESTS_SERVICE_SERVICE_TEST_SERVER_H_
#define EDDY_TESTS_SERVICE_SERVICE_TEST_SERVER_H_

#include <chrono>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/limits.h"

namespace eddy::service {

template <typename Service, typename Grpc>
class ServiceTestServer {
 public:
  explicit ServiceTestServer(const ServerLimits& limits = ServerLimits()) : service_(limits) {
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.SetMaxReceiveMessageSize(limits.max_message_bytes);
    builder.SetMaxSendMessageSize(limits.max_message_bytes);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    stub_ = Grpc::NewStub(
        grpc::CreateChannel(absl::StrCat("127.0.0.1:", port), grpc::InsecureChannelCredentials()));
  }
  ~ServiceTestServer() { Shutdown(); }

  typename Grpc::Stub& stub() { return *stub_; }

  // Waits for running handlers to return (no cancellation): how long that
  // takes (seconds) shows whether a handler stopped when its call ended.
  double Shutdown() {
    const auto start = std::chrono::steady_clock::now();
    if (server_ != nullptr) server_->Shutdown();
    server_.reset();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

 private:
  Service service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<typename Grpc::Stub> stub_;
};

// The status has `code` and its message names `field`.
inline void ExpectError(const grpc::Status& status, grpc::StatusCode code,
                        const std::string& field) {
  EXPECT_EQ(status.error_code(), code) << status.error_message();
  EXPECT_NE(status.error_message().find(field), std::string::npos)
      << "message \"" << status.error_message() << "\" does not name " << field;
}

}  // namespace eddy::service

#endif  // EDDY_TESTS_SERVICE_SERVICE_TEST_SERVER_H_
