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

// Moves the items of `in_flight` due at `step` into their receivers' lists (cleared first), keeping
// the rest in order; returns how many were delivered.
template <class Flight, class Item>
long deliver(int step, std::vector<Flight>& in_flight, std::vector<std::vector<Item>>& lists,
             Item Flight::*item) {
  for (auto& list : lists) list.clear();
  long delivered = 0;
  std::size_t kept = 0;
  for (Flight& flight : in_flight) {
    if (flight.deliver_step <= step) {
      lists[static_cast<std::size_t>(flight.receiver)].push_back(std::move(flight.*item));
      ++delivered;
    } else {
      if (&in_flight[kept] != &flight) in_flight[kept] = std::move(flight);
      ++kept;
    }
  }
  in_flight.resize(kept);
  return delivered;
}

}  // namespace

void SimulatedNetwork::exchange(int step, std::span<const control::NeighborMessage> messages,
                                std::span<const Vec2> positions_m,
                                std::span<const std::uint8_t> silent) {
  const auto is_silent = [&](std::size_t robot) { return !silent.empty() && silent[robot] != 0; };
  // A lossless network draws nothing: its streams feed nothing else, so the run is the same.
  const bool lossy = params_.drop_probability > 0.0;
  for (std::size_t sender = 0; sender < neighbors_.size(); ++sender) {
    if (is_silent(sender)) continue;
    for (int receiver : neighbors_[sender]) {
      const auto r = static_cast<std::size_t>(receiver);
      const bool in_range = (positions_m[sender] - positions_m[r]).norm() <= params_.range_m;
      if (!in_range || (lossy && rng_.bernoulli(params_.drop_probability))) {
        ++lost_;
        continue;
      }
      in_flight_.push_back({step + params_.delay_steps, receiver, messages[sender]});
    }
  }
  delivered_ += deliver(step, in_flight_, inboxes_, &InFlight::message);
  if (!params_.beacons) return;
  const std::size_t robots = neighbors_.size();
  // Who is within range of each sender, from a grid of range-sized cells (every robot where the
  // range is unbounded); each sender's hearers in index order, as a loop over all robots would.
  const bool bounded = std::isfinite(params_.range_m) && params_.range_m > 0.0;
  if (bounded) {
    grid_.build(positions_m.first(robots), params_.range_m);
  } else {
    hearers_.resize(robots);
    for (std::size_t r = 0; r < robots; ++r) hearers_[r] = r;
  }
  for (std::size_t sender = 0; sender < robots; ++sender) {
    if (is_silent(sender)) continue;
    ++beacons_sent_;
    const control::NeighborMessage& m = messages[sender];
    const control::Beacon beacon{m.sender,   m.stamp_s,  m.position_m,        m.velocity_mps,
                                 m.escaping, m.yielding, m.escape_clearance_m};
    if (bounded) grid_.within(positions_m[sender], params_.range_m, hearers_);
    for (const std::size_t receiver : hearers_) {
      if (receiver == sender || (lossy && beacon_rng_.bernoulli(params_.drop_probability))) {
        continue;
      }
      beacons_in_flight_.push_back(
          {step + params_.delay_steps, static_cast<int>(receiver), beacon});
    }
  }
  (void)deliver(step, beacons_in_flight_, beacon_inboxes_, &BeaconInFlight::beacon);
}

std::span<const control::Beacon> SimulatedNetwork::beacons(int robot) const {
  return beacon_inboxes_.at(static_cast<std::size_t>(robot));
}

std::span<const control::NeighborMessage> SimulatedNetwork::inbox(int robot) const {
  return inboxes_.at(static_cast<std::size_t>(robot));
}

}  // namespace safeform::comm
