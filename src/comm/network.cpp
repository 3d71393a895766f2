#include "safeform/comm/network.hpp"

#include <fmt/format.h>

#include <algorithm>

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
      rng_(Rng::derive(seed, 0x6E6574)) {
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

void SimulatedNetwork::exchange(int step, std::span<const control::NeighborMessage> messages,
                                std::span<const Vec2> positions_m) {
  for (std::size_t sender = 0; sender < neighbors_.size(); ++sender) {
    for (int receiver : neighbors_[sender]) {
      const auto r = static_cast<std::size_t>(receiver);
      const bool in_range = (positions_m[sender] - positions_m[r]).norm() <= params_.range_m;
      if (!in_range || rng_.bernoulli(params_.drop_probability)) {
        ++lost_;
        continue;
      }
      in_flight_.push_back({step + params_.delay_steps, receiver, messages[sender]});
    }
  }
  for (auto& inbox : inboxes_) inbox.clear();
  // Deliver what is due, keeping the rest in order.
  std::size_t kept = 0;
  for (InFlight& flight : in_flight_) {
    if (flight.deliver_step <= step) {
      inboxes_[static_cast<std::size_t>(flight.receiver)].push_back(std::move(flight.message));
      ++delivered_;
    } else {
      if (&in_flight_[kept] != &flight) in_flight_[kept] = std::move(flight);
      ++kept;
    }
  }
  in_flight_.resize(kept);
}

std::span<const control::NeighborMessage> SimulatedNetwork::inbox(int robot) const {
  return inboxes_.at(static_cast<std::size_t>(robot));
}

}  // namespace safeform::comm
