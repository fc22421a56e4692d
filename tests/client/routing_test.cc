#include "client/common/routing.h"

#include "client/common/status_name.h"
#include "gtest/gtest.h"

namespace eddy::client {
namespace {

TEST(Routing, ReplicaIdsGoToThePodUnderTheHeadlessService) {
  EXPECT_EQ(SessionTarget("eddyd.sim.svc.cluster.local:50051", "eddyd-1/s-0123456789ab"),
            "eddyd-1.eddyd.sim.svc.cluster.local:50051");
  EXPECT_EQ(SessionTarget("eddyd:50051", "eddyd-0/s-0123456789ab"), "eddyd-0.eddyd:50051");
  // Already the pod's own address.
  EXPECT_EQ(SessionTarget("eddyd-0.eddyd:50051", "eddyd-0/s-0123456789ab"), "eddyd-0.eddyd:50051");
}

TEST(Routing, PlainIdsAndLiteralAddressesAreLeftAlone) {
  EXPECT_EQ(SessionTarget("eddyd:50051", "s-0123456789ab"), "eddyd:50051");
  EXPECT_EQ(SessionTarget("127.0.0.1:50051", "eddyd-1/s-0123456789ab"), "127.0.0.1:50051");
  EXPECT_EQ(SessionTarget("localhost:50051", "eddyd-1/s-0123456789ab"), "localhost:50051");
  EXPECT_EQ(SessionTarget("[::1]:50051", "eddyd-1/s-0123456789ab"), "[::1]:50051");
  EXPECT_EQ(SessionTarget("dns:///eddyd:50051", "eddyd-1/s-0123456789ab"), "dns:///eddyd:50051");
  EXPECT_EQ(SessionTarget("eddyd", "eddyd-1/s-0123456789ab"), "eddyd");  // no port
}

TEST(Routing, StatelessCallsResolveEveryReplica) {
  EXPECT_EQ(StatelessTarget("eddyd.sim.svc:50051"), "dns:///eddyd.sim.svc:50051");
  EXPECT_EQ(StatelessTarget("127.0.0.1:50051"), "127.0.0.1:50051");
  EXPECT_EQ(StatelessTarget("localhost:50051"), "localhost:50051");
  EXPECT_EQ(StatelessTarget("dns:///eddyd:50051"), "dns:///eddyd:50051");
  EXPECT_TRUE(IsLiteralHost("10.1.2.3"));
  EXPECT_FALSE(IsLiteralHost("eddyd-0.eddyd"));
}

TEST(StatusCodeName, NamesEveryGrpcCode) {
  EXPECT_STREQ(StatusCodeName(0), "OK");
  EXPECT_STREQ(StatusCodeName(5), "NOT_FOUND");
  EXPECT_STREQ(StatusCodeName(8), "RESOURCE_EXHAUSTED");
  EXPECT_STREQ(StatusCodeName(14), "UNAVAILABLE");
  EXPECT_STREQ(StatusCodeName(16), "UNAUTHENTICATED");
  EXPECT_STREQ(StatusCodeName(17), "UNKNOWN");
  EXPECT_STREQ(StatusCodeName(-1), "UNKNOWN");
}

}  // namespace
}  // namespace eddy::client
