#include "safeform/comm/network.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "safeform/core/error.hpp"

namespace safeform::comm {

void NetworkParams::validate() const {
  if (!(range_m > 0.0)) throw Error("network range_m must be > 0");
  if (delay_steps < 0) throw Error("network delay_steps must be >= 0");
  if (!(drop_probability >= 0.0 && drop_probability <= 1.0)) {
    throw Error("network drop_probability must be in [0, 1]");
  }
}

SimulatedNetwork::SimulatedNetwork(int robots, const std::vector<std::pair<int, int>>& edges,
                                   NetworkParams params, std::uint64_t seed)
    : params_(params),
      neighbors_(static_cast<std::size_t>(robots)),
      inboxes_(static_cast<std::size_t>(robots)),
      beacon_inboxes_(static_cast<std::size_t>(robots)),
      rng_(Rng::derive(seed, 0x6E6574)),
      beacon_rng_(Rng::derive(seed, 0x626561)) {
  params_.validate();
  for (const auto& [a, b] : edges) {
    if (a < 0 || b < 0 || a >= robots || b >= robots || a == b) {
      throw Error(fmt::format("network edge ({}, {}) must join two different robots in [0, {})", a,
                              b, robots));
    }
    neighbors_[static_cast<std::size_t>(a)].push_back(b);
    neighbors_[static_cast<std::size_t>(b)].push_back(a);
  }
  for (auto& list : neighbors_) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
}

namespace {

// Appends the items of `in_flight` due at `step` to their receivers' lists, keeping the rest in
// order; returns how many were delivered.
template <class InFlightList, class Lists, class Member>
long deliver(int step, InFlightList& in_flight, Lists& lists, Member item) {
  long delivered = 0;
  std::size_t kept = 0;
  for (std::size_t k = 0; k < in_flight.size(); ++k) {
    auto& flight = in_flight[k];
    if (flight.deliver_step <= step) {
      lists[static_cast<std::size_t>(flight.receiver)].append() = flight.*item;
      ++delivered;
    } else {
      if (kept != k) std::swap(in_flight[kept], flight);  // swapped, so no storage is lost
      ++kept;
    }
  }
  in_flight.truncate(kept);
  return delivered;
}

}  // namespace

void SimulatedNetwork::exchange(int step, std::span<const control::NeighborMessage> messages,
                                std::span<const Vec2> positions_m,
                                std::span<const std::uint8_t> silent, WorkerPool* pool) {
  const auto is_silent = [&](std::size_t robot) { return !silent.empty() && silent[robot] != 0; };
  // A lossless network draws nothing: its streams feed nothing else, so the run is the same.
  const bool lossy = params_.drop_probability > 0.0;
  // What earlier steps sent arrives first; with no delay, this step's go straight to their
  // receivers, after it.
  const bool immediate = params_.delay_steps == 0;
  for (auto& inbox : inboxes_) inbox.clear();
  delivered_ += deliver(step, in_flight_, inboxes_, &InFlight::message);
  for (std::size_t sender = 0; sender < neighbors_.size(); ++sender) {
    if (is_silent(sender)) continue;
    for (int receiver : neighbors_[sender]) {
      const auto r = static_cast<std::size_t>(receiver);
      const bool in_range = (positions_m[sender] - positions_m[r]).norm() <= params_.range_m;
      if (!in_range || (lossy && rng_.bernoulli(params_.drop_probability))) {
        ++lost_;
        continue;
      }
      if (immediate) {
        inboxes_[r].append() = messages[sender];
        ++delivered_;
        continue;
      }
      InFlight& flight = in_flight_.append();
      flight.deliver_step = step + params_.delay_steps;
      flight.receiver = receiver;
      flight.message = messages[sender];
    }
  }
  for (auto& list : beacon_inboxes_) list.clear();
  if (!params_.beacons) return;
  (void)deliver(step, beacons_in_flight_, beacon_inboxes_, &BeaconInFlight::beacon);
  const std::size_t robots = neighbors_.size();
  // Who is within range of each robot, from a grid of range-sized cells (every robot where the
  // range is unbounded), in index order.
  const bool bounded = std::isfinite(params_.range_m) && params_.range_m > 0.0;
  if (bounded) grid_.build(positions_m.first(robots), params_.range_m);
  in_range_.resize(robots);
  // On the pool, each job takes a block of consecutive robots, so that two threads seldom write
  // to the same cache line of the lists.
  const auto for_each_robot = [&](const auto& body) {
    if (pool == nullptr) {
      for (std::size_t i = 0; i < robots; ++i) body(i);
      return;
    }
    constexpr std::size_t kBlock = 32;
    pool->run((robots + kBlock - 1) / kBlock, [&](std::size_t block, std::size_t) {
      for (std::size_t i = block * kBlock; i < std::min(robots, (block + 1) * kBlock); ++i) body(i);
    });
  };
  for_each_robot([&](std::size_t i) {
    std::vector<std::size_t>& near = in_range_[i];
    if (bounded) {
      grid_.within(positions_m[i], params_.range_m, near);
    } else {
      near.resize(robots);
      for (std::size_t r = 0; r < robots; ++r) near[r] = r;
    }
    std::erase(near, i);
  });
  for (std::size_t sender = 0; sender < robots; ++sender) {
    if (!is_silent(sender)) ++beacons_sent_;
  }
  if (!lossy && immediate) {
    // Nothing is drawn or queued, so each receiver gathers its own, senders in index order as
    // the loop below would deliver them.
    for_each_robot([&](std::size_t receiver) {
      for (const std::size_t sender : in_range_[receiver]) {
        if (!is_silent(sender)) {
          beacon_inboxes_[receiver].append() = control::Beacon::of(messages[sender]);
        }
      }
    });
    return;
  }
  for (std::size_t sender = 0; sender < robots; ++sender) {
    if (is_silent(sender)) continue;
    const control::Beacon beacon = control::Beacon::of(messages[sender]);
    for (const std::size_t receiver : in_range_[sender]) {
      if (lossy && beacon_rng_.bernoulli(params_.drop_probability)) continue;
      if (immediate) {
        beacon_inboxes_[receiver].append() = beacon;
      } else {
        beacons_in_flight_.append() = {step + params_.delay_steps, static_cast<int>(receiver),
                                       beacon};
      }
    }
  }
}

std::span<const control::Beacon> SimulatedNetwork::beacons(int robot) const {
  return beacon_inboxes_.at(static_cast<std::size_t>(robot)).view();
}

std::span<const control::NeighborMessage> SimulatedNetwork::inbox(int robot) const {
  return inboxes_.at(static_cast<std::size_t>(robot)).view();
}

}  // namespace safeform::comm
