#include "safeform/comm/network.hpp"

#include <gtest/gtest.h>

#include "safeform/core/error.hpp"

namespace safeform::comm {
namespace {

std::vector<control::NeighborMessage> messages(int robots, int step) {
  std::vector<control::NeighborMessage> out(static_cast<std::size_t>(robots));
  for (int i = 0; i < robots; ++i) {
    out[static_cast<std::size_t>(i)].sender = i;
    out[static_cast<std::size_t>(i)].stamp_s = static_cast<double>(step);
  }
  return out;
}

const std::vector<Vec2> kLine{{0, 0}, {1, 0}, {2, 0}};

TEST(SimulatedNetwork, DeliversAlongEdgesOnly) {
  SimulatedNetwork net(3, {{0, 1}}, {}, 1);
  net.exchange(0, messages(3, 0), kLine);
  ASSERT_EQ(net.inbox(0).size(), 1U);
  EXPECT_EQ(net.inbox(0)[0].sender, 1);
  ASSERT_EQ(net.inbox(1).size(), 1U);
  EXPECT_EQ(net.inbox(1)[0].sender, 0);
  EXPECT_TRUE(net.inbox(2).empty());
  EXPECT_EQ(net.delivered(), 2);
}

TEST(SimulatedNetwork, BeaconsReachEveryTeammateInRangeNotOnlyNeighbours) {
  SimulatedNetwork net(3, {{0, 1}}, {.range_m = 1.5}, 1);
  std::vector<control::NeighborMessage> sent = messages(3, 0);
  sent[2].position_m = {2, 0};
  sent[2].velocity_mps = {0.1, 0};
  net.exchange(0, sent, kLine);
  // Robot 1 hears both others (robot 2 is no graph neighbour), robot 0 only robot 1 (2 m to 2).
  ASSERT_EQ(net.beacons(1).size(), 2U);
  EXPECT_EQ(net.beacons(1)[0].sender, 0);
  EXPECT_EQ(net.beacons(1)[1].sender, 2);
  EXPECT_EQ(net.beacons(1)[1].position_at(2.0), Vec2(2.2, 0));
  ASSERT_EQ(net.beacons(0).size(), 1U);
  EXPECT_EQ(net.beacons(0)[0].sender, 1);
  EXPECT_EQ(net.beacons_sent(), 3);
  EXPECT_EQ(net.inbox(1).size(), 1U);  // messages still only along the edge
}

TEST(SimulatedNetwork, BeaconsCanBeTurnedOff) {
  SimulatedNetwork net(3, {{0, 1}}, {.beacons = false}, 1);
  net.exchange(0, messages(3, 0), kLine);
  EXPECT_TRUE(net.beacons(1).empty());
  EXPECT_EQ(net.beacons_sent(), 0);
  EXPECT_EQ(net.inbox(1).size(), 1U);
}

TEST(SimulatedNetwork, SilentRobotsSendNothing) {
  SimulatedNetwork net(3, {{0, 1}, {1, 2}}, {}, 1);
  const std::vector<std::uint8_t> silent{0, 1, 0};
  net.exchange(0, messages(3, 0), kLine, silent);
  EXPECT_TRUE(net.inbox(0).empty());
  EXPECT_TRUE(net.inbox(2).empty());
  EXPECT_EQ(net.inbox(1).size(), 2U);  // it still hears
  for (const int robot : {0, 2}) {
    for (const control::Beacon& b : net.beacons(robot)) EXPECT_NE(b.sender, 1);
  }
  EXPECT_EQ(net.beacons_sent(), 2);
}

TEST(SimulatedNetwork, RangeLimitsDelivery) {
  SimulatedNetwork net(3, {{0, 1}, {0, 2}}, {.range_m = 1.5}, 1);
  net.exchange(0, messages(3, 0), kLine);
  EXPECT_EQ(net.inbox(0).size(), 1U);  // robot 2 is 2 m away
  EXPECT_TRUE(net.inbox(2).empty());
  EXPECT_EQ(net.lost(), 2);
}

TEST(SimulatedNetwork, DelayShiftsDelivery) {
  SimulatedNetwork net(2, {{0, 1}}, {.delay_steps = 2}, 1);
  for (int step = 0; step < 5; ++step) {
    net.exchange(step, messages(2, step), kLine);
    if (step < 2) {
      EXPECT_TRUE(net.inbox(1).empty());
    } else {
      ASSERT_EQ(net.inbox(1).size(), 1U);
      EXPECT_EQ(net.inbox(1)[0].stamp_s, step - 2);
    }
  }
}

TEST(SimulatedNetwork, DropsAtTheGivenRateDeterministically) {
  const auto run = [](std::uint64_t seed) {
    SimulatedNetwork net(2, {{0, 1}}, {.drop_probability = 0.3}, seed);
    for (int step = 0; step < 5000; ++step) net.exchange(step, messages(2, step), kLine);
    return std::pair{net.delivered(), net.lost()};
  };
  const auto [delivered, lost] = run(9);
  EXPECT_EQ(delivered + lost, 10000);
  EXPECT_NEAR(static_cast<double>(lost) / 10000.0, 0.3, 0.02);
  EXPECT_EQ(run(9), std::pair(delivered, lost));
}

TEST(SimulatedNetwork, RejectsBadConfiguration) {
  EXPECT_THROW(SimulatedNetwork(2, {{0, 2}}, {}, 1), Error);
  EXPECT_THROW(SimulatedNetwork(2, {{1, 1}}, {}, 1), Error);
  EXPECT_THROW(SimulatedNetwork(2, {}, {.delay_steps = -1}, 1), Error);
  EXPECT_THROW(SimulatedNetwork(2, {}, {.drop_probability = 1.5}, 1), Error);
  EXPECT_THROW(SimulatedNetwork(2, {}, {.range_m = 0.0}, 1), Error);
}

}  // namespace
}  // namespace safeform::comm
