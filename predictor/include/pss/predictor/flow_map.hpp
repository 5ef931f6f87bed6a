// Where robots drive: a map of the directions robots were seen moving in, per place, learned
// causally from the sync stream, for the rollouts that have no route to follow (no goal, or a goal
// the robot does not drive straight to): at a junction, a door or the end of a corridor the
// rollout turns the way robots went before.
//
// The world's floor is cut into square cells of `cell` metres; each holds a count per direction
// (`directions` sectors of the circle). A sync that drives counts its direction of travel in its
// cell; two consecutive syncs of one robot no more than `chord_gap` s apart whose straight chord
// is free in the planner's grid count the chord's direction in every cell it crosses (every
// `chord_step` metres), as the robot drove along it. This is CLiFF-map's per-cell distribution of
// headings in its simplest form: counts over fixed sectors, which are exact to add and to take
// away (a map rebuilt from the same syncs is the same map), with no speeds (the speed profile has
// those). Memory: only the cells robots crossed are kept, 32 bytes of counts each and the hash
// table's own (a robot's 512 syncs through an office cross a few hundred cells: tens of KB).
// A count never exceeds what one window of syncs adds (each sync its direction and the chord's
// points to the next, chord_gap x top speed / chord_step of them), far below 65535.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <unordered_map>
#include <vector>

#include "pss/predictor/sync_message.hpp"

namespace pss {

class ValueIterationPlanner;

struct FlowMapParams {
  std::size_t history = 512;    // the most recent syncs learned from
  double cell = 1.0;            // m
  double chord_gap = 8.0;       // s: consecutive syncs farther apart say little of the way between
  double chord_step = 0.5;      // m
  double driving_speed = 0.05;  // m/s: slower syncs do not tell a direction
};

class FlowMap {
 public:
  static constexpr int kDirections = 16;  // sectors of the circle

  // covering the planner's grid; chords are checked against its free cells
  FlowMap(const ValueIterationPlanner& planner, FlowMapParams params = {});

  // Learns `m`, the newest sync of the robot: its direction and the chord from the one before;
  // the oldest beyond `history` is taken away again (each sync counts its own direction and
  // its chord to the next), so that the map is the one of its window however it was built.
  void learn(const SyncMessage& m);

  // The direction (rad) robots drove in at p that a robot heading `heading` would take: of the
  // sectors within `most_turn` of the heading with counts, the one with the most counts weighted
  // by (1 + cos(turn)) / 2, as the mean direction of it and its neighbours; none where no sector
  // within reach has at least `least` counts.
  std::optional<double> direction(const Eigen::Vector2d& p, double heading, double most_turn,
                                  int least = 2) const;

  std::uint32_t count(const Eigen::Vector2d& p, double direction) const;  // of p's sector
  std::size_t cells() const { return counts_.size(); }                    // crossed, with a count
  std::size_t bytes() const;
  const FlowMapParams& params() const { return params_; }

 private:
  using Counts = std::array<std::uint16_t, kDirections>;
  // p's cell; none outside the map
  std::optional<std::uint32_t> cell_of(const Eigen::Vector2d& p) const;
  const Counts* counts_of(const Eigen::Vector2d& p) const;
  int sector_of(double direction) const;
  double sector_centre(int sector) const;
  void count_at(const Eigen::Vector2d& p, double direction, int count);
  void add(const SyncMessage& m, int count);
  void add_chord(const SyncMessage& a, const SyncMessage& b, int count);
  std::deque<SyncMessage> syncs_;  // the window, without their plans

  const ValueIterationPlanner& planner_;
  FlowMapParams params_;
  Eigen::Vector2d origin_;
  int width_ = 0, height_ = 0;
  std::unordered_map<std::uint32_t, Counts> counts_;  // per cell crossed, per sector
};

}  // namespace pss
