#include "safeform/comm/network.hpp"

#include <gtest/gtest.h>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"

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

// Beacons on a pool of three threads arrive as on none, and as a check of every pair gives when
// nothing is dropped or delayed: each receiver hears every other robot within range that is not
// silent, senders in index order.
TEST(SimulatedNetwork, BeaconsOnAPoolArriveAsWithoutOne) {
  constexpr int kRobots = 60;
  constexpr double kRangeM = 1.0;
  const NetworkParams settings[] = {{.range_m = kRangeM},
                                    {.range_m = kRangeM, .drop_probability = 0.3},
                                    {.range_m = kRangeM, .delay_steps = 2},
                                    {}};
  WorkerPool pool(kRobots, 3);
  for (const NetworkParams& params : settings) {
    SimulatedNetwork alone(kRobots, {{0, 1}}, params, 5);
    SimulatedNetwork shared(kRobots, {{0, 1}}, params, 5);
    Rng rng(11);
    for (int step = 0; step < 20; ++step) {
      std::vector<control::NeighborMessage> sent = messages(kRobots, step);
      std::vector<Vec2> positions;
      std::vector<std::uint8_t> silent;
      for (int i = 0; i < kRobots; ++i) {
        positions.emplace_back(rng.uniform(0.0, 4.0), rng.uniform(0.0, 4.0));
        sent[static_cast<std::size_t>(i)].position_m = positions.back();
        silent.push_back(rng.bernoulli(0.1) ? 1 : 0);
      }
      alone.exchange(step, sent, positions, silent);
      shared.exchange(step, sent, positions, silent, &pool);
      for (int r = 0; r < kRobots; ++r) {
        std::vector<int> heard;
        for (const control::Beacon& b : shared.beacons(r)) heard.push_back(b.sender);
        std::vector<int> heard_alone;
        for (const control::Beacon& b : alone.beacons(r)) heard_alone.push_back(b.sender);
        ASSERT_EQ(heard, heard_alone) << "receiver " << r << " at step " << step;
        if (params.drop_probability > 0.0 || params.delay_steps > 0) continue;
        std::vector<int> in_range;
        for (int s = 0; s < kRobots; ++s) {
          const auto k = static_cast<std::size_t>(s);
          if (s != r && silent[k] == 0 &&
              (positions[k] - positions[static_cast<std::size_t>(r)]).norm() <= params.range_m) {
            in_range.push_back(s);
          }
        }
        ASSERT_EQ(heard, in_range) << "receiver " << r << " at step " << step;
      }
    }
    EXPECT_EQ(shared.beacons_sent(), alone.beacons_sent());
    EXPECT_GT(shared.beacons_sent(), 0);
  }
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
