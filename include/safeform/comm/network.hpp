#pragma once
/// @file
/// The simulated network between robots: messages travel only along graph edges, within range,
/// after a fixed delay, and may be dropped with a seeded probability.

#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "safeform/control/agent_io.hpp"
#include "safeform/core/parallel.hpp"
#include "safeform/core/random.hpp"
#include "safeform/geometry/neighbor_grid.hpp"

namespace safeform::comm {

/// Network model parameters.
struct NetworkParams {
  double range_m =
      std::numeric_limits<double>::infinity();  ///< max sender–receiver distance [m], > 0
  int delay_steps = 0;          ///< steps between sending and delivery, ≥ 0 (0: same step)
  double drop_probability = 0;  ///< chance that one message on one edge is lost, in [0, 1]
  /// Every robot also broadcasts a Beacon that each teammate within range hears, with the same
  /// delay and loss as messages; false is the paper's setting (graph neighbours only).
  bool beacons = true;

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// Delivers robots' messages to their graph neighbours and their beacons to every teammate in
/// range.
class SimulatedNetwork {
 public:
  /// @throws safeform::Error for invalid parameters or an edge naming a robot outside [0, robots).
  SimulatedNetwork(int robots, const std::vector<std::pair<int, int>>& edges, NetworkParams params,
                   std::uint64_t seed);

  /// Sends every robot's message of step `step` (messages[i] from robot i, at positions[i]), and
  /// its beacon (the message's sender, stamp, position and velocity) when beacons are on, and
  /// fills each robot's inbox and beacon list with what arrives at this step. Robots with
  /// `silent[i] != 0` (a halted robot; the span may be empty) send nothing. With a `pool`, each
  /// robot's range query for the beacons runs on it, and so does their delivery when nothing is
  /// dropped or delayed; what arrives is the same with or without one.
  void exchange(int step, std::span<const control::NeighborMessage> messages,
                std::span<const Vec2> positions_m, std::span<const std::uint8_t> silent = {},
                WorkerPool* pool = nullptr);

  /// Messages robot i received in the last exchange.
  [[nodiscard]] std::span<const control::NeighborMessage> inbox(int robot) const;
  /// Beacons robot i received in the last exchange.
  [[nodiscard]] std::span<const control::Beacon> beacons(int robot) const;
  /// Beacons sent so far (one per robot per step with beacons on, whoever hears it).
  [[nodiscard]] long beacons_sent() const { return beacons_sent_; }

  /// Messages delivered so far.
  [[nodiscard]] long delivered() const { return delivered_; }
  /// Messages lost so far (dropped, or out of range when sent).
  [[nodiscard]] long lost() const { return lost_; }

 private:
  // A list whose elements outlive clear(), so that refilling it with items of the same sizes (a
  // message's payload) allocates nothing.
  template <class T>
  class ReusedList {
   public:
    void clear() { size_ = 0; }
    // The next element, to be assigned: one left by an earlier clear(), or a new one.
    T& append() {
      if (size_ == items_.size()) items_.emplace_back();
      return items_[size_++];
    }
    // Keeps the first `size` items.
    void truncate(std::size_t size) { size_ = size; }
    [[nodiscard]] std::size_t size() const { return size_; }
    [[nodiscard]] T& operator[](std::size_t k) { return items_[k]; }
    [[nodiscard]] std::span<const T> view() const { return {items_.data(), size_}; }

   private:
    std::vector<T> items_;
    std::size_t size_ = 0;
  };
  struct InFlight {
    int deliver_step = 0;
    int receiver = 0;
    control::NeighborMessage message;
  };
  struct BeaconInFlight {
    int deliver_step = 0;
    int receiver = 0;
    control::Beacon beacon;
  };
  NetworkParams params_;
  std::vector<std::vector<int>> neighbors_;
  std::vector<ReusedList<control::NeighborMessage>> inboxes_;
  ReusedList<InFlight> in_flight_;
  std::vector<ReusedList<control::Beacon>> beacon_inboxes_;
  ReusedList<BeaconInFlight> beacons_in_flight_;
  geometry::NeighborGrid grid_;  // the positions of this step, for the beacons' range
  // in_range_[i]: the other robots within range of robot i this step, in index order. Range is
  // symmetric, so these are both the robots that hear i and those that i hears.
  std::vector<std::vector<std::size_t>> in_range_;
  Rng rng_;
  Rng beacon_rng_;  // its own stream, so beacons leave the messages' drops unchanged
  long beacons_sent_ = 0;
  long delivered_ = 0;
  long lost_ = 0;
};

}  // namespace safeform::comm
