// The tracker on synthetic scans with known answers: velocity after k scans (constant velocity and
// oscillation), track identity and motion through a split and a merge in view, static
// classification from a moving sensor, memory build-up and decay.
#include "safeform/perception/tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"
#include "safeform/geometry/raycast.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::perception {
namespace {

const geometry::Polygon kSquare({{-0.1, -0.1}, {0.1, -0.1}, {0.1, 0.1}, {-0.1, 0.1}});

struct Rig {
  LidarParams lidar_params;
  Lidar lidar{lidar_params};
  ObstacleTracker tracker;
  explicit Rig(const TrackerParams& params = {}) : tracker(params, lidar_params.range_noise_m) {}
  Rng rng{1};
  Scan scan;

  void observe(const Pose2& sensor, const geometry::Polygon& world_shape, double t) {
    lidar.scan(sensor, std::span(&world_shape, 1), {}, rng, scan);
    tracker.update(scan, {}, t);
  }
  /// A scan of several shapes and of teammates (whose returns the tracker drops).
  void observe(const Pose2& sensor, std::span<const geometry::Polygon> shapes,
               std::span<const geometry::Disc> teammates, double t) {
    lidar.scan(sensor, shapes, teammates, rng, scan);
    tracker.update(scan, teammates, t);
  }
};

/// The estimates whose pieces are nearer `shape` than any of `others`, and within 7 cm of it (a
/// piece is its visible face pushed thickness_m = 5 cm back from the sensor), judged by the mean
/// of their vertices.
std::vector<EstimatedObstacle> estimates_on(const ObstacleTracker& tracker,
                                            const geometry::Polygon& shape,
                                            std::span<const geometry::Polygon> others = {}) {
  std::vector<EstimatedObstacle> on;
  for (const EstimatedObstacle& e : tracker.estimates()) {
    Vec2 mean = Vec2::Zero();
    for (const Vec2& v : e.polygon.vertices()) mean += v;
    mean /= static_cast<double>(e.polygon.vertices().size());
    const double d = geometry::signed_distance(shape, mean).distance_m;
    const bool nearest = std::all_of(others.begin(), others.end(), [&](const auto& other) {
      return geometry::signed_distance(other, mean).distance_m > d;
    });
    if (nearest && d <= 0.07) on.push_back(e);
  }
  return on;
}

TEST(Tracker, ConstantVelocityIsEstimatedWithinABoundAfterTenScans) {
  Rig rig;
  const Vec2 velocity(0.2, 0.05);
  double worst_late = 0.0;
  for (int k = 0; k < 40; ++k) {
    const double t = 0.1 * k;
    rig.observe(Pose2{Vec2(0.0, -1.0), 0.0},
                kSquare.transformed(Pose2{Vec2(-0.6, 0.0) + velocity * t, 0.0}), t);
    ASSERT_EQ(rig.tracker.tracks().size(), 1U) << t;
    if (k >= 10) {
      worst_late = std::max(worst_late, (rig.tracker.tracks()[0].velocity_mps - velocity).norm());
    }
  }
  // σ = 0.01 m, 0.1 s scans; the south face and one side face in view. Measured 0.037 m/s; the
  // stated bound is 0.05 m/s after 10 scans.
  std::printf("constant velocity: worst error after 10 scans %.4f m/s\n", worst_late);
  EXPECT_LT(worst_late, 0.05);
  EXPECT_TRUE(rig.tracker.tracks()[0].moving);
  EXPECT_EQ(rig.tracker.estimates().front().velocity_mps, rig.tracker.tracks()[0].velocity_mps);
}

/// Worst errors after 2 s of a square oscillating along `axis` (peak speed 0.236 m/s, peak
/// acceleration 0.093 m/s²), seen from (−1, 0) with a 2 m range, each the median over ten
/// seeds of the range noise (one seed's worst case says more of that seed than of the tracker).
struct OscillationErrors {
  double velocity_mps = 0.0;                  ///< of the velocity
  double velocity_along_axis_mps = 0.0;       ///< of its component along the axis
  double acceleration_along_axis_mps2 = 0.0;  ///< of the acceleration's component along the axis
};
OscillationErrors oscillation_errors(const Vec2& axis, unsigned seed) {
  Rig rig;
  rig.rng = Rng(seed);
  rig.lidar_params.max_range_m = 2.0;
  rig.lidar = Lidar(rig.lidar_params);
  const double amplitude = 0.6;
  const double omega = 2.0 * std::numbers::pi / 16.0;
  OscillationErrors worst;
  for (int k = 0; k < 200; ++k) {
    const double t = 0.1 * k;
    const Vec2 offset = amplitude * std::sin(omega * t) * axis;
    rig.observe(Pose2{Vec2(-1.0, 0.0), 0.0}, kSquare.transformed(Pose2{offset, 0.0}), t);
    if (k < 20) continue;
    const Track& track = rig.tracker.tracks()[0];
    const Vec2 velocity = amplitude * omega * std::cos(omega * t) * axis;
    const Vec2 acceleration = -amplitude * omega * omega * std::sin(omega * t) * axis;
    worst.velocity_mps = std::max(worst.velocity_mps, (track.velocity_mps - velocity).norm());
    worst.velocity_along_axis_mps =
        std::max(worst.velocity_along_axis_mps, std::abs(axis.dot(track.velocity_mps - velocity)));
    worst.acceleration_along_axis_mps2 =
        std::max(worst.acceleration_along_axis_mps2,
                 std::abs(axis.dot(track.acceleration_mps2 - acceleration)));
  }
  return worst;
}
OscillationErrors median_oscillation_errors(const Vec2& axis) {
  constexpr int kSeeds = 10;
  std::array<OscillationErrors, kSeeds> runs;
  for (int s = 0; s < kSeeds; ++s) runs[s] = oscillation_errors(axis, static_cast<unsigned>(s + 1));
  const auto median = [&](double OscillationErrors::*field) {
    std::array<double, kSeeds> values{};
    for (int s = 0; s < kSeeds; ++s) values[s] = runs[s].*field;
    std::sort(values.begin(), values.end());
    return 0.5 * (values[kSeeds / 2 - 1] + values[kSeeds / 2]);
  };
  return {median(&OscillationErrors::velocity_mps),
          median(&OscillationErrors::velocity_along_axis_mps),
          median(&OscillationErrors::acceleration_along_axis_mps2)};
}

TEST(Tracker, OscillationTowardTheSensorIsFollowedClosely) {
  // Motion along the normal of the face in view: the component the obstacle barriers use.
  const OscillationErrors e = median_oscillation_errors(Vec2::UnitX());
  std::printf(
      "oscillation along the face normal: median worst errors after 2 s: %.4f m/s (%.4f along "
      "it), acceleration %.4f m/s²\n",
      e.velocity_mps, e.velocity_along_axis_mps, e.acceleration_along_axis_mps2);
  EXPECT_LT(e.velocity_along_axis_mps, 0.08);
  EXPECT_LT(e.acceleration_along_axis_mps2, 0.13);
  // Sideways, only the face's two ends and the centroid measure it.
  EXPECT_LT(e.velocity_mps, 0.1);
}

TEST(Tracker, OscillationAlongTheFaceInViewIsFollowedWithBoundedLag) {
  // Motion along the face in view: only its two ends (corners) and the centroid measure it.
  const OscillationErrors e = median_oscillation_errors(Vec2::UnitY());
  std::printf(
      "oscillation along the face: median worst errors after 2 s: %.4f m/s, acceleration %.4f "
      "m/s²\n",
      e.velocity_mps, e.acceleration_along_axis_mps2);
  EXPECT_LT(e.velocity_mps, 0.1);
}

/// Classifications and estimates of a square oscillating toward a sensor at (−1, 0) for 60 s
/// (amplitude 0.6 m, period 30 s: peak speed 0.126 m/s, slower than static_speed_mps for about 2 s
/// at each of its four reversals).
struct ReversalRecord {
  int moving_steps_after_confirmation = 0;  ///< steps classified moving after first confirmed
  int steps_after_confirmation = 0;         ///< steps after first confirmed
  double worst_velocity_error_at_reversal_mps = 0.0;  ///< of the reported estimate, |cos| < 0.2
};
ReversalRecord follow_reversals(const TrackerParams& params) {
  Rig rig(params);
  rig.lidar_params.max_range_m = 2.0;
  rig.lidar = Lidar(rig.lidar_params);
  const double amplitude = 0.6;
  const double omega = 2.0 * std::numbers::pi / 30.0;
  ReversalRecord record;
  bool confirmed = false;
  for (int k = 0; k < 600; ++k) {
    const double t = 0.1 * k;
    const Vec2 offset(amplitude * std::sin(omega * t), 0.0);
    rig.observe(Pose2{Vec2(-1.0, 0.0), 0.0}, kSquare.transformed(Pose2{offset, 0.0}), t);
    EXPECT_EQ(rig.tracker.tracks().size(), 1U) << t;
    const Track& track = rig.tracker.tracks()[0];
    confirmed = confirmed || track.confirmed_mover;
    if (!confirmed) continue;
    ++record.steps_after_confirmation;
    record.moving_steps_after_confirmation += track.moving ? 1 : 0;
    if (std::abs(std::cos(omega * t)) < 0.2) {
      const EstimatedObstacle& e = rig.tracker.estimates().front();
      const Vec2 velocity(amplitude * omega * std::cos(omega * t), 0.0);
      record.worst_velocity_error_at_reversal_mps =
          std::max(record.worst_velocity_error_at_reversal_mps, (e.velocity_mps - velocity).norm());
    }
  }
  return record;
}

TEST(Tracker, AMoverKeepsItsMotionEstimateThroughItsReversals) {
  const ReversalRecord r = follow_reversals(TrackerParams{});
  std::printf(
      "reversals: moving %d of %d steps after confirmation, worst velocity error %.4f m/s\n",
      r.moving_steps_after_confirmation, r.steps_after_confirmation,
      r.worst_velocity_error_at_reversal_mps);
  EXPECT_GT(r.steps_after_confirmation, 500);
  EXPECT_EQ(r.moving_steps_after_confirmation, r.steps_after_confirmation);
  // Measured 0.081 m/s, at the reversal nearest the sensor (0.3 m away), where the estimate lags.
  EXPECT_LT(r.worst_velocity_error_at_reversal_mps, 0.1);

  // Without the rule (a mover is never confirmed) the slow reversals are reported static, with
  // no velocity and no acceleration, just as the obstacle turns back toward the sensor.
  TrackerParams never_confirmed;
  never_confirmed.mover_confirm_s = 1e9;
  Rig rig(never_confirmed);
  rig.lidar_params.max_range_m = 2.0;
  rig.lidar = Lidar(rig.lidar_params);
  const double omega = 2.0 * std::numbers::pi / 30.0;
  int static_steps_after_moving = 0;
  bool moved = false;
  for (int k = 0; k < 600; ++k) {
    const double t = 0.1 * k;
    rig.observe(Pose2{Vec2(-1.0, 0.0), 0.0},
                kSquare.transformed(Pose2{Vec2(0.6 * std::sin(omega * t), 0.0), 0.0}), t);
    moved = moved || rig.tracker.tracks()[0].moving;
    static_steps_after_moving += moved && !rig.tracker.tracks()[0].moving ? 1 : 0;
  }
  EXPECT_GT(static_steps_after_moving, 0);
}

TEST(Tracker, SharpReversalsTowardTheSensorDoNotRunTheEstimateAway) {
  // A square (turned 0.3 rad: two faces in view) goes back and forth toward a sensor at 0.19 m/s,
  // reversing at once every 4 s. After each reversal the estimate lags, and the model frame with
  // it; a model that kept every view of the last memory_s became a slab of the face at each
  // offset it was registered at, into which any scan registers without a correction, and the
  // velocity ran free (0.33 m/s off 2 s after a reversal). The newest view of a face supersedes
  // the older ones.
  Rig rig;
  const double speed = 0.19;
  const double leg_s = 4.0;
  double worst = 0.0;
  for (int k = 0; k < 600; ++k) {
    const double t = 0.1 * k;
    const double phase = std::fmod(t, 2.0 * leg_s);
    const bool approaching = phase < leg_s;
    const double y = approaching ? 0.9 - speed * phase : 0.9 - speed * (2.0 * leg_s - phase);
    rig.observe(Pose2{Vec2(0.0, -0.5), 0.0}, kSquare.transformed(Pose2{Vec2(0.05, y), 0.3}), t);
    ASSERT_EQ(rig.tracker.tracks().size(), 1U) << t;
    if (t < leg_s || std::fmod(t, leg_s) < 2.0) continue;
    const Vec2 velocity(0.0, approaching ? -speed : speed);
    worst = std::max(worst, (rig.tracker.tracks()[0].velocity_mps - velocity).norm());
  }
  std::printf("sharp reversals: worst velocity error 2–4 s after a reversal %.4f m/s\n", worst);
  // Measured 0.12 m/s.
  EXPECT_LT(worst, 0.15);
}

TEST(Tracker, MotionAlongAFaceWithoutVisibleEndsIsNotInvented) {
  // A 4 m wall slides along itself at 0.2 m/s past a sensor 0.5 m away whose 1.5 m range never
  // reaches its ends: that motion is unobservable, and the estimate must not make one up.
  Rig rig;
  const geometry::Polygon wall({{-2.0, 0.0}, {2.0, 0.0}, {2.0, 0.1}, {-2.0, 0.1}});
  for (int k = 0; k < 40; ++k) {
    const double t = 0.1 * k;
    rig.observe(Pose2{Vec2(0.0, -0.5), 0.0}, wall.transformed(Pose2{Vec2(0.2 * t - 0.4, 0.0), 0.0}),
                t);
    ASSERT_EQ(rig.tracker.tracks().size(), 1U);
    EXPECT_LT(rig.tracker.tracks()[0].velocity_mps.norm(), 0.1) << t;
  }
}

TEST(Tracker, AMoverSplitInViewKeepsItsIdentityAndItsMotion) {
  // A 0.6 m bar crosses in front of the sensor at 0.15 m/s, behind a teammate: the teammate's
  // shadow splits its returns into two clusters for more than 2 s, and slides along it. Every
  // piece of it stays the same track and carries its motion.
  Rig rig;
  const Vec2 velocity(0.15, -0.03);
  const geometry::Polygon bar({{-0.3, -0.1}, {0.3, -0.1}, {0.3, 0.1}, {-0.3, 0.1}});
  const geometry::Disc teammate{Vec2(0.0, 0.0), 0.045};
  const Pose2 sensor{Vec2(0.0, -1.0), 0.0};
  int split_scans = 0;
  int mover_id = -1;
  for (int k = 0; k < 40; ++k) {
    const double t = 0.1 * k;
    const geometry::Polygon square = bar.transformed(Pose2{Vec2(-0.45, 0.35) + velocity * t, 0.0});
    rig.observe(sensor, std::span(&square, 1), std::span(&teammate, 1), t);
    const std::vector<EstimatedObstacle> on = estimates_on(rig.tracker, square);
    ASSERT_FALSE(on.empty()) << t;
    if (k == 10) mover_id = on.front().track;
    std::vector<int> ids;
    for (const EstimatedObstacle& e : on) ids.push_back(e.track);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    ASSERT_EQ(ids.size(), 1U) << "the square is one track at t = " << t;
    if (k < 10) continue;
    EXPECT_EQ(ids.front(), mover_id) << t;
    std::size_t clusters =
        cluster_scan(rig.scan, std::span(&teammate, 1), rig.lidar_params.range_noise_m, {}).size();
    split_scans += clusters >= 2 ? 1 : 0;
    // (Along the bar its motion is measured by its silhouette ends only: the bound of sideways
    // motion in OscillationTowardTheSensorIsFollowedClosely.)
    for (const EstimatedObstacle& e : on) {
      EXPECT_LT((e.velocity_mps - velocity).norm(), 0.15) << t;
    }
  }
  EXPECT_GE(split_scans, 15);  // the split did happen
}

TEST(Tracker, AMoverMergedInViewWithAWallKeepsItsMotionAndTheWallStaysStatic) {
  // A square slides up past the right end of a wall, 2 cm from it, its front face passing the
  // wall's: while the two faces are at nearly the same range their returns form one cluster. The
  // wall stays static and the square keeps its identity and motion throughout.
  Rig rig;
  const Vec2 velocity(0.0, 0.1);
  const geometry::Polygon wall({{-0.8, 0.0}, {0.0, 0.0}, {0.0, 0.2}, {-0.8, 0.2}});
  const Pose2 sensor{Vec2(-0.1, -1.0), 0.0};
  int merged_scans = 0;
  int mover_id = -1;
  int wall_id = -1;
  for (int k = 0; k < 50; ++k) {
    const double t = 0.1 * k;
    const geometry::Polygon square =
        kSquare.transformed(Pose2{Vec2(0.12, -0.4) + velocity * t, 0.0});
    const std::array shapes{wall, square};
    rig.observe(sensor, shapes, {}, t);
    const std::vector<EstimatedObstacle> on_square =
        estimates_on(rig.tracker, square, std::span(&wall, 1));
    const std::vector<EstimatedObstacle> on_wall =
        estimates_on(rig.tracker, wall, std::span(&square, 1));
    ASSERT_FALSE(on_square.empty()) << t;
    ASSERT_FALSE(on_wall.empty()) << t;
    if (k == 15) {
      mover_id = on_square.front().track;
      wall_id = on_wall.front().track;
    }
    merged_scans +=
        cluster_scan(rig.scan, {}, rig.lidar_params.range_noise_m, {}).size() == 1 ? 1 : 0;
    if (k < 15) continue;
    // Every piece is the wall's, static, or the square's, with its motion. (Where the two touch
    // in view, a return at the junction may go to the other one: the wall may remember a return
    // of the square's corner for a while, and the square may carry one of the wall's corner.)
    int mover_pieces = 0;
    int wall_pieces = 0;
    for (const std::vector<EstimatedObstacle>* pieces : {&on_square, &on_wall}) {
      for (const EstimatedObstacle& e : *pieces) {
        if (e.track == wall_id) {
          EXPECT_EQ(e.velocity_mps, Vec2::Zero()) << t;
          wall_pieces += pieces == &on_wall ? 1 : 0;
          continue;
        }
        EXPECT_EQ(e.track, mover_id) << t;
        EXPECT_LT((e.velocity_mps - velocity).norm(), 0.06) << t;
        mover_pieces += pieces == &on_square ? 1 : 0;
      }
    }
    EXPECT_GT(mover_pieces, 0) << t;
    EXPECT_GT(wall_pieces, 0) << t;
  }
  EXPECT_GE(merged_scans, 5);  // the merge did happen
}

TEST(Tracker, StaticObstacleSeenFromAPassingRobotStaysStatic) {
  Rig rig;
  for (int k = 0; k < 60; ++k) {
    const double t = 0.1 * k;
    rig.observe(Pose2{Vec2(-1.2 + 0.04 * k, -0.6), 0.0}, kSquare, t);
    ASSERT_EQ(rig.tracker.tracks().size(), 1U);
    EXPECT_FALSE(rig.tracker.tracks()[0].moving) << t;
    for (const EstimatedObstacle& e : rig.tracker.estimates()) {
      EXPECT_EQ(e.velocity_mps, Vec2::Zero());
    }
  }
}

// A robot drives down a 0.3 m corridor between two 1 m walls. Seen from inside, each wall's face
// runs from corner to corner, both silhouettes, while its returns crowd beside the robot and thin
// out toward the far corner: their mean slides with the robot at about half its speed, and it
// once made both walls movers halfway in (corridors_1, 2026-12-22). The corners do not slide, and
// the walls stay static.
TEST(Tracker, TheWallsOfACorridorStayStaticWhileARobotDrivesThroughIt) {
  Rig rig;
  const std::array<geometry::Polygon, 2> walls{
      geometry::Polygon({{0.0, -0.65}, {1.0, -0.65}, {1.0, -0.15}, {0.0, -0.15}}),
      geometry::Polygon({{0.0, 0.15}, {1.0, 0.15}, {1.0, 0.65}, {0.0, 0.65}})};
  double fastest_mps = 0.0;
  for (int k = 0; k < 75; ++k) {
    const double t = 0.1 * k;
    rig.observe(Pose2{Vec2(-0.4 + 0.02 * k, 0.0), 0.0}, walls, {}, t);
    for (const Track& track : rig.tracker.tracks()) {
      EXPECT_FALSE(track.moving) << t;
      fastest_mps = std::max(fastest_mps, track.velocity_mps.norm());
    }
  }
  EXPECT_LT(fastest_mps, 2.0 * TrackerParams{}.static_speed_mps);
}

double cover(const std::vector<EstimatedObstacle>& estimates, const Vec2& p) {
  double d = std::numeric_limits<double>::infinity();
  for (const EstimatedObstacle& e : estimates) {
    d = std::min(d, geometry::signed_distance(e.polygon, p).distance_m - e.margin_m);
  }
  return d;
}

/// A wall 0.1 m thick whose face, 1.2 m long, lies 0.4 m ahead of a sensor at the origin.
geometry::Polygon wall_ahead() {
  return geometry::Polygon({{0.4, -0.6}, {0.5, -0.6}, {0.5, 0.6}, {0.4, 0.6}});
}

// A wall seen again and again from one place: once the track is remembered its face is given
// through the means of its memory cells, each drawn in by 3σ/√n, with the margin half the beam
// spacing, plus half a cell next to a corner or an end that could not be restored
// (docs/composed.md#what-the-robot-knows-of-a-wall), and the true face stays within the
// estimate grown by its margin, scan after scan. (At one place the noise carries returns across
// cell borders, so some cells keep n = 1 and the smallest margin does not fall below the
// single-scan one.)
TEST(Tracker, AFaceSeenAgainAndAgainStaysWithinItsMargin) {
  Rig rig;
  const geometry::Polygon wall = wall_ahead();
  const Pose2 sensor{Vec2::Zero(), 0.0};
  const auto largest_margin = [&] {
    double m = 0.0;
    for (const EstimatedObstacle& e : rig.tracker.estimates()) m = std::max(m, e.margin_m);
    return m;
  };
  const auto face_within_margin = [&] {
    for (double y = -0.4; y <= 0.4; y += 0.02) {
      if (cover(rig.tracker.estimates(), Vec2(0.4, y)) > 1e-9) return false;
    }
    return true;
  };
  const double sigma = rig.lidar_params.range_noise_m;
  const TrackerParams params;
  for (int k = 0; k < 60; ++k) {
    rig.observe(sensor, wall, 0.1 * k);
    ASSERT_FALSE(rig.tracker.estimates().empty());
    EXPECT_TRUE(face_within_margin()) << "scan " << k;
  }
  // n ≥ 1: never more than a remembered run's 3σ + one cell (a face in view gets at most 3σ + half
  // the beam spacing at the wall's far end, 0.72 m, + half a cell: less).
  EXPECT_LE(largest_margin(), 3.0 * sigma + params.memory_cell_m + 1e-12);
}

// The same wall: the estimate grown by its margin stands in front of the true face by a
// single scan's 3σ and sampling margin at first (4.9 cm here), and, once the track is remembered,
// by less and less as its memory cells average more returns (each mean drawn in by 3σ/√n): 1.5 cm
// after 20 scans, 1.3 cm after 40. Repeated consistent observations shrink it.
TEST(Tracker, AFaceSeenAgainAndAgainIsEstimatedEverCloser) {
  Rig rig;
  const geometry::Polygon wall = wall_ahead();
  const Pose2 sensor{Vec2::Zero(), 0.0};
  // Mean over the face's middle of how far in front of it the grown estimate begins [m].
  const auto mean_protrusion = [&] {
    double sum = 0.0;
    int n = 0;
    for (double y = -0.3; y <= 0.3 + 1e-9; y += 0.02, ++n) {
      double x = 0.25;
      while (x < 0.4 && cover(rig.tracker.estimates(), Vec2(x, y)) > 0.0) x += 0.0005;
      sum += 0.4 - x;
    }
    return sum / n;
  };
  std::vector<double> protrusion;  // after 1, 10, 20, 30 and 40 scans
  for (int k = 0; k < 40; ++k) {
    rig.observe(sensor, wall, 0.1 * k);
    if (k == 0 || k % 10 == 9) protrusion.push_back(mean_protrusion());
  }
  const double sigma = rig.lidar_params.range_noise_m;
  EXPECT_GT(protrusion[0], 3.0 * sigma);  // 3σ drawn in, plus the sampling margin
  // Single scans until the track is remembered (after about a second), then the cell means.
  EXPECT_LT(protrusion[2], protrusion[0] - 2.0 * sigma);
  EXPECT_LE(protrusion[3], protrusion[2]);
  EXPECT_LE(protrusion[4], protrusion[3]);
  EXPECT_GE(protrusion[4], 0.0);  // and it still covers the face
}

// A corridor's wall seen from inside it, beside the robot 0.14 m away and reaching 2.4 m ahead
// (campaign scene corridors_17, 0.276 m wide, where 2 × 1.25 cm is all the room there is). Each
// stretch of its face takes half the beam spacing at its own farthest point, not at its cluster's
// farthest return (beyond 0.85 m, 7.4 mm or more): the piece beside the robot, within 0.3 m of
// it, takes at most 2.6 mm, and the densely sampled face (to 0.6 m, 13° from the beams) stays
// inside the estimate grown by its margin, scan after scan.
TEST(Tracker, EachStretchOfAFaceTakesTheSamplingMarginAtItsOwnRange) {
  const geometry::Polygon wall({{-0.1, 0.14}, {2.4, 0.14}, {2.4, 0.3}, {-0.1, 0.3}});
  const Pose2 sensor{Vec2::Zero(), 0.0};
  int uncovered = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Rig rig;
    rig.rng = Rng(seed);
    for (int k = 0; k < 30; ++k) {
      rig.observe(sensor, wall, 0.1 * k);
      for (double x = 0.0; x <= 0.6; x += 0.02) {
        uncovered += cover(rig.tracker.estimates(), Vec2(x, 0.14)) > 1e-9;
      }
    }
    const EstimatedObstacle* beside = nullptr;
    double nearest_m = std::numeric_limits<double>::infinity();
    for (const EstimatedObstacle& e : rig.tracker.estimates()) {
      const double d = geometry::signed_distance(e.polygon, Vec2(0.0, 0.14)).distance_m;
      if (d < nearest_m) {
        nearest_m = d;
        beside = &e;
      }
    }
    ASSERT_NE(beside, nullptr);
    EXPECT_LE(beside->margin_m, sampling_margin_m(0.3, rig.scan.angle_step_rad)) << "seed " << seed;
  }
  EXPECT_EQ(uncovered, 0);
}

// A wall seen head-on from 0.6 m until it is remembered, then from 15 cm in front of its face,
// looking along it: there this scan's returns fall in some of the face's memory cells and not in
// others, and each mean they miss became a remembered piece of its own, standing in front of the
// face by its drawn-in noise bound with a cell's margin (a corridor's mouth, corridors_17). Those
// that the beams either side of them pass, to meet the face beyond, are left out: over the
// stretch the beams meet within 0.5 m, in 25 scans (five seeds), at most 4 such pieces stand in
// front of the face (23 without the rule).
TEST(Tracker, ARememberedMeanInFrontOfTheFaceTheBeamsMeetIsLeftOut) {
  const geometry::Polygon wall({{-1.0, 0.3}, {1.0, 0.3}, {1.0, 0.4}, {-1.0, 0.4}});
  int in_front = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Rig rig;
    rig.rng = Rng(seed);
    for (int k = 0; k < 20; ++k) rig.observe(Pose2{Vec2(0.0, -0.3), 0.0}, wall, 0.1 * k);
    for (int k = 0; k < 5; ++k) {
      rig.observe(Pose2{Vec2(-0.9, 0.15), 0.0}, wall, 2.0 + 0.1 * k);
      for (const EstimatedObstacle& e : rig.tracker.estimates()) {
        const Vec2& first = e.polygon.vertices().front();
        if (e.confidence >= 1.0 || first.x() < -0.75 || first.x() > -0.25) continue;
        double front_y = 1.0;
        for (const Vec2& v : e.polygon.vertices()) front_y = std::min(front_y, v.y());
        in_front += front_y < 0.3;
      }
    }
  }
  EXPECT_LE(in_front, 4);
}

// A face that lies on a memory cell border (x = 0.42 m, 14 cells of 3 cm): the noise files each
// return on one side of the border or the other, and a mean of only the returns on one side would
// sit 0.8σ off the face for good. A return joins the mean of its stretch of surface across the
// border, so the face is averaged as a whole: after 40 scans the estimate's front, along each
// beam to the face, stands in front of it by its drawn-in noise bound 3σ/√25 (plus at most 5 mm
// of the means' own noise), never behind it by more than its margin, and on average as far as
// in front of a face in the middle of a cell (x = 0.435 m), within 3 mm.
TEST(Tracker, AFaceOnACellBorderIsAveragedWithoutBias) {
  const auto mean_front_m = [](double face_x_m) {
    Rig rig;
    const geometry::Polygon wall(
        {{face_x_m, -0.6}, {face_x_m + 0.1, -0.6}, {face_x_m + 0.1, 0.6}, {face_x_m, 0.6}});
    const Pose2 sensor{Vec2::Zero(), 0.0};
    const double sigma = rig.lidar_params.range_noise_m;
    for (int k = 0; k < 40; ++k) rig.observe(sensor, wall, 0.1 * k);
    std::vector<geometry::Polygon> pieces;
    double margin_m = 0.0;
    for (const EstimatedObstacle& e : rig.tracker.estimates()) {
      pieces.push_back(e.polygon);
      margin_m = std::max(margin_m, e.margin_m);
    }
    double sum_m = 0.0;
    int beams = 0;
    for (double y = -0.3; y <= 0.3; y += 0.01, ++beams) {
      const Vec2 direction = Vec2(face_x_m, y).normalized();
      const double true_range_m = Vec2(face_x_m, y).norm();
      const std::optional<geometry::RayHit> hit =
          geometry::cast_ray(Vec2::Zero(), direction, 2.0, pieces, {});
      if (!hit) {
        ADD_FAILURE() << "no estimate at y = " << y;
        continue;
      }
      const double front_m = true_range_m - hit->distance_m;
      EXPECT_LE(front_m, 3.0 * sigma / 5.0 + 0.005) << face_x_m << " " << y;
      EXPECT_GE(front_m, -margin_m) << face_x_m << " " << y;
      sum_m += front_m;
    }
    return sum_m / beams;
  };
  EXPECT_NEAR(mean_front_m(0.42), mean_front_m(0.435), 0.003);
}

// A 3 cm wall seen from its east side until its east face is remembered, then from its west side
// (σ = 1 cm). Near the middle the west face's returns lie within a cell's diagonal plus the noise
// bound of the east face's cell means and are averaged in: the same stretch of surface, seen
// again. Toward the ends they fall in other cells, and the east face's means there lie behind
// them on their beams by less than that bound (3 cm / cos 56° = 5.4 cm at the ends, against
// 7.2–8.5 cm): those are the same surface too, which this scan's pieces (its face pushed 5 cm back)
// cover, and they are left out. Kept, such remembered returns beyond a corner (the noisy ones a
// wall end at a gap's mouth leaves) stood up to 2 cm into the gap with a cell's margin on top.
TEST(Tracker, ARememberedFaceJustBehindTheFaceInViewIsLeftOut) {
  Rig rig;
  const geometry::Polygon wall({{0.40, -0.6}, {0.43, -0.6}, {0.43, 0.6}, {0.40, 0.6}});
  for (int k = 0; k < 30; ++k) rig.observe(Pose2{Vec2(0.83, 0.0), 0.0}, wall, 0.1 * k);
  rig.observe(Pose2{Vec2(0.0, 0.0), 0.0}, wall, 3.0);
  ASSERT_EQ(rig.tracker.tracks().size(), 1U);
  for (const EstimatedObstacle& e : rig.tracker.estimates()) {
    EXPECT_EQ(e.confidence, 1.0) << "a remembered piece, not this scan's";
  }
}

// A box in front of a wall, seen until it is remembered (a blind scan shows its remembered pieces),
// then taken away: the beams toward where its face was now return from the wall behind it, well
// beyond the remembered means, and those are left out at once instead of standing there for
// memory_s.
TEST(Tracker, ARememberedFaceThatTheBeamsNowPassThroughIsLeftOut) {
  const geometry::Polygon box({{0.0, 0.0}, {0.4, 0.0}, {0.4, 0.4}, {0.0, 0.4}});
  const geometry::Polygon wall({{0.8, -0.6}, {0.9, -0.6}, {0.9, 1.0}, {0.8, 1.0}});
  const std::array<geometry::Polygon, 2> both{box, wall};
  const Pose2 sensor{Vec2(-0.6, 0.2), 0.0};
  const auto pieces_on_box = [&](const ObstacleTracker& tracker) {
    int pieces = 0;
    for (const EstimatedObstacle& e : tracker.estimates()) {
      pieces += geometry::signed_distance(box, e.polygon.vertices().front()).distance_m < 0.07;
    }
    return pieces;
  };
  Rig rig;
  for (int k = 0; k < 15; ++k) rig.observe(sensor, both, {}, 0.1 * k);
  LidarParams blind;
  blind.max_range_m = 0.1;
  Lidar(blind).scan(sensor, both, {}, rig.rng, rig.scan);
  rig.tracker.update(rig.scan, {}, 1.5);
  ASSERT_GT(pieces_on_box(rig.tracker), 0);
  rig.observe(sensor, std::span(&wall, 1), {}, 1.6);
  EXPECT_EQ(pieces_on_box(rig.tracker), 0);
}

// A robot 2 cm from the long face of a triangular block (campaign scene fast_movers_51), seen
// at ever more grazing angles toward the face's far end 0.2 m away, σ = 1 cm. The return at the
// cluster's end has no normal of its own and faces the sensor, 65° off the face's. Taken as
// twins on that normal, the cell means along the face ran together into one, the face near the
// robot dropped out of the estimate, and the robot drove into the block. Every point of the
// face in view stays inside the estimate grown by its margin, scan after scan, over ten seeds.
TEST(Tracker, AFaceSeenFromCloseByAtAGrazingAngleStaysCovered) {
  const geometry::Polygon block({{-1.3604, -0.0092}, {-1.3597, -0.2694}, {-0.9812, 0.1122}});
  const Pose2 sensor{Vec2(-1.17, -0.169), 0.0};
  const Vec2 far_end(-1.3597, -0.2694);
  const Vec2 along = (Vec2(-0.9812, 0.1122) - far_end).normalized();
  int uncovered = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Rig rig;
    rig.rng = Rng(seed);
    for (int k = 0; k < 40; ++k) {
      rig.observe(sensor, block, 0.1 * k);
      for (int cm = 2; cm <= 30; ++cm) {
        uncovered += cover(rig.tracker.estimates(), far_end + 0.01 * cm * along) > 1e-9;
      }
    }
  }
  EXPECT_EQ(uncovered, 0);
}

TEST(Tracker, MemoryBuildsUpGeometryAndDecays) {
  TrackerParams params;
  params.memory_s = 8.0;  // longer than the quarter circle below
  Rig rig(params);
  const geometry::Polygon box({{0.0, 0.0}, {0.4, 0.0}, {0.4, 0.4}, {0.0, 0.4}});
  // Seen from the west (only the west face), then from the south-west round to the south (only
  // the south face at the end), the sensor moving at 0.2 m/s on a quarter circle about the box's
  // centre (6.3 s).
  // (A track is remembered once it has stayed slow for static_confirm_s = 1 s.)
  for (int k = 0; k < 15; ++k) rig.observe(Pose2{Vec2(-0.6, 0.2), 0.0}, box, 0.1 * k);
  const Vec2 west_face(0.0, 0.2);
  EXPECT_LE(cover(rig.tracker.estimates(), west_face), 0.0);
  const Vec2 centre(0.2, 0.2);
  const int steps = 40;  // 40 scans 0.16 s apart
  for (int k = 0; k <= steps; ++k) {
    const double angle = std::numbers::pi + 0.5 * std::numbers::pi * k / steps;
    rig.observe(Pose2{centre + 0.8 * Vec2(std::cos(angle), std::sin(angle)), 0.0}, box,
                1.5 + 0.16 * k);
  }
  // (At grazing incidence a face can split into two clusters, so there may be two tracks.)
  ASSERT_FALSE(rig.tracker.tracks().empty());
  for (const Track& t : rig.tracker.tracks()) EXPECT_FALSE(t.moving);
  // Now both faces are part of the estimate, although only the south one is in view.
  EXPECT_LE(cover(rig.tracker.estimates(), Vec2(0.2, 0.0)), 0.0);
  EXPECT_LE(cover(rig.tracker.estimates(), west_face), 0.0);
  double remembered_confidence = 1.0;
  for (const EstimatedObstacle& e : rig.tracker.estimates()) {
    if (geometry::signed_distance(e.polygon, west_face).distance_m <= 0.0) {
      remembered_confidence = std::min(remembered_confidence, e.confidence);
    }
  }
  EXPECT_LT(remembered_confidence, 1.0);  // faded
  // Out of sight for longer than memory_s (8 s): forgotten.
  LidarParams blind;
  blind.max_range_m = 0.1;
  const Lidar short_lidar(blind);
  for (int k = 0; k < 90; ++k) {
    short_lidar.scan(Pose2{Vec2(3.0, 3.0), 0.0}, std::span(&box, 1), {}, rig.rng, rig.scan);
    rig.tracker.update(rig.scan, {}, 8.0 + 0.1 * k);
  }
  EXPECT_TRUE(rig.tracker.tracks().empty());
  EXPECT_TRUE(rig.tracker.estimates().empty());
}

// A remembered wall that jumps back 1.5 cm once (as a face end that slides with the viewpoint
// seems to), with static_speed_mps at 1.2 cm/s: its speed estimate strays above that for a few
// scans without reaching the moving threshold (2.4 cm/s), and its face in view is still given by
// its remembered means (drawn in by 3σ/√n, lagging the jump by at most its 1.5 cm), not by single
// returns drawn in by 3σ.
TEST(Tracker, ARememberedWallStaysRememberedThroughASpeedBlip) {
  TrackerParams params;
  params.static_speed_mps = 0.012;
  Rig rig(params);
  const auto wall_at = [](double x) {
    return geometry::Polygon({{x, -0.6}, {x + 0.1, -0.6}, {x + 0.1, 0.6}, {x, 0.6}});
  };
  const Pose2 sensor{Vec2::Zero(), 0.0};
  const auto front_gap_m = [&](double face_x_m) {  // how far in front of the face, straight ahead
    std::vector<geometry::Polygon> pieces;
    for (const EstimatedObstacle& e : rig.tracker.estimates()) pieces.push_back(e.polygon);
    const std::optional<geometry::RayHit> hit =
        geometry::cast_ray(Vec2::Zero(), Vec2::UnitX(), 2.0, pieces, {});
    return hit ? face_x_m - hit->distance_m : std::numeric_limits<double>::infinity();
  };
  for (int k = 0; k < 30; ++k) rig.observe(sensor, wall_at(0.435), 0.1 * k);
  ASSERT_EQ(rig.tracker.tracks().size(), 1U);
  double fastest_mps = 0.0;
  double worst_gap_m = 0.0;
  for (int k = 30; k < 45; ++k) {
    rig.observe(sensor, wall_at(0.45), 0.1 * k);
    ASSERT_EQ(rig.tracker.tracks().size(), 1U);
    const Track& t = rig.tracker.tracks()[0];
    EXPECT_FALSE(t.moving) << k;
    fastest_mps = std::max(fastest_mps, t.velocity_mps.norm());
    worst_gap_m = std::max(worst_gap_m, front_gap_m(0.45));
  }
  const double sigma = rig.lidar_params.range_noise_m;
  EXPECT_GT(fastest_mps, params.static_speed_mps);  // the blip the test is about
  EXPECT_LT(worst_gap_m, 2.5 * sigma);              // single returns would stand 3σ in front
}

// A box remembered as static for 3 s that then moves across the view at 0.1 m/s is a mover again
// within a second and a half: being remembered does not hold a track static once it moves.
TEST(Tracker, ARememberedBoxThatStartsToMoveIsAMoverAgainSoon) {
  Rig rig;
  const Pose2 sensor{Vec2::Zero(), 0.0};
  const auto box_at = [](double y) {
    return geometry::Polygon({{0.6, y - 0.1}, {0.8, y - 0.1}, {0.8, y + 0.1}, {0.6, y + 0.1}});
  };
  for (int k = 0; k < 30; ++k) rig.observe(sensor, box_at(0.0), 0.1 * k);
  ASSERT_EQ(rig.tracker.tracks().size(), 1U);
  ASSERT_FALSE(rig.tracker.tracks()[0].moving);
  std::optional<double> moving_after_s;
  for (int k = 1; k <= 30 && !moving_after_s; ++k) {
    rig.observe(sensor, box_at(0.01 * k), 2.9 + 0.1 * k);
    for (const Track& t : rig.tracker.tracks()) {
      if (t.moving) moving_after_s = 0.1 * k;
    }
  }
  ASSERT_TRUE(moving_after_s.has_value());
  EXPECT_LE(*moving_after_s, 1.5);
}

TEST(Tracker, RejectsInvalidParameters) {
  TrackerParams params;
  params.jerk_density = 0.0;
  EXPECT_THROW(ObstacleTracker{params}, Error);
  params = TrackerParams{};
  params.clusters.split_tolerance_m = 0.02;  // below 3σ = 0.03 m
  EXPECT_THROW(ObstacleTracker(params, 0.01), Error);
  params = TrackerParams{};
  params.memory_s = 0.0;
  EXPECT_THROW(ObstacleTracker{params}, Error);
}

}  // namespace
}  // namespace safeform::perception
