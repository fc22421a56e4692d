// eddyd's grpc.health.v1.Health (server/service/health.h): Check and Watch
// as gRPC's default service answers them, through an in-process EddyServer.

#include "server/service/health.h"

#include <chrono>
#include <memory>
#include <thread>

#include "absl/strings/str_cat.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/server.h"

namespace eddy::service {
namespace {

using Response = grpc::health::v1::HealthCheckResponse;

std::unique_ptr<grpc::ClientContext> Context() {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  return c;
}

std::unique_ptr<EddyServer> StartServer() {
  EddyServer::Options options;
  options.listen = "127.0.0.1:0";
  options.workers = 1;
  auto started = EddyServer::Start(options);
  EXPECT_TRUE(started.ok()) << started.status();
  return std::move(started).value();
}

std::unique_ptr<grpc::health::v1::Health::Stub> Connect(const EddyServer& server) {
  return grpc::health::v1::Health::NewStub(grpc::CreateChannel(
      absl::StrCat("127.0.0.1:", server.port()), grpc::InsecureChannelCredentials()));
}

TEST(HealthService, CheckIsServingForTheServerAndNotFoundForAnotherName) {
  auto server = StartServer();
  auto health = Connect(*server);
  grpc::health::v1::HealthCheckRequest request;
  Response response;
  ASSERT_TRUE(health->Check(Context().get(), request, &response).ok());
  EXPECT_EQ(response.status(), Response::SERVING);
  request.set_service("eddy.v1.Nothing");
  EXPECT_EQ(health->Check(Context().get(), request, &response).error_code(),
            grpc::StatusCode::NOT_FOUND);
  server->Shutdown(absl::Seconds(1));
}

TEST(HealthService, WatchSendsServingThenNotServingWhenShutdownBegins) {
  auto server = StartServer();
  auto health = Connect(*server);
  grpc::health::v1::HealthCheckRequest request;
  auto context = Context();
  auto reader = health->Watch(context.get(), request);
  Response response;
  ASSERT_TRUE(reader->Read(&response));
  EXPECT_EQ(response.status(), Response::SERVING);
  // Shutdown waits (up to its grace) for calls in flight, this Watch too.
  std::thread stopper([&] { server->Shutdown(absl::Seconds(30)); });
  ASSERT_TRUE(reader->Read(&response));
  EXPECT_EQ(response.status(), Response::NOT_SERVING);
  context->TryCancel();
  while (reader->Read(&response)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  stopper.join();
}

TEST(HealthService, WatchOfAnotherNameIsServiceUnknownUntilCancelled) {
  auto server = StartServer();
  auto health = Connect(*server);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service("eddy.v1.Nothing");
  auto context = Context();
  auto reader = health->Watch(context.get(), request);
  Response response;
  ASSERT_TRUE(reader->Read(&response));
  EXPECT_EQ(response.status(), Response::SERVICE_UNKNOWN);
  context->TryCancel();
  while (reader->Read(&response)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  server->Shutdown(absl::Seconds(1));
}

}  // namespace
}  // namespace eddy::service
