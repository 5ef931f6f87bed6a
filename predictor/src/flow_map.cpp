#include "pss/predictor/flow_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "pss/predictor/occupancy_grid.hpp"
#include "pss/predictor/planner.hpp"

namespace pss {

FlowMap::FlowMap(const ValueIterationPlanner& planner, FlowMapParams params)
    : planner_(planner), params_(params) {
  params_.cell = std::max(params_.cell, 0.05);
  const OccupancyGrid& grid = planner.inflated_grid();
  origin_ = grid.origin();
  width_ = std::max(1, static_cast<int>(std::ceil(grid.width() * grid.cell_size() / params_.cell)));
  height_ =
      std::max(1, static_cast<int>(std::ceil(grid.height() * grid.cell_size() / params_.cell)));
}

std::size_t FlowMap::bytes() const {
  // the nodes (a key, the counts and the list's link) and the bucket array
  return counts_.size() * (sizeof(std::pair<const std::uint32_t, Counts>) + sizeof(void*)) +
         counts_.bucket_count() * sizeof(void*);
}

std::optional<std::uint32_t> FlowMap::cell_of(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d q = (p - origin_) / params_.cell;
  if (!(q.x() >= 0.0 && q.y() >= 0.0 && q.x() < width_ && q.y() < height_)) return std::nullopt;
  return static_cast<std::uint32_t>(static_cast<int>(q.y()) * width_ + static_cast<int>(q.x()));
}

const FlowMap::Counts* FlowMap::counts_of(const Eigen::Vector2d& p) const {
  const auto cell = cell_of(p);
  if (!cell) return nullptr;
  const auto it = counts_.find(*cell);
  return it == counts_.end() ? nullptr : &it->second;
}

int FlowMap::sector_of(double direction) const {
  const double turns = direction / (2.0 * std::numbers::pi);
  const double f = turns - std::floor(turns);  // [0, 1)
  return std::min(kDirections - 1, static_cast<int>(f * kDirections));
}

double FlowMap::sector_centre(int sector) const {
  return (sector + 0.5) * 2.0 * std::numbers::pi / kDirections;
}

void FlowMap::count_at(const Eigen::Vector2d& p, double direction, int count) {
  const auto cell = cell_of(p);
  if (!cell) return;
  Counts& counts = counts_[*cell];
  std::uint16_t& c = counts[static_cast<std::size_t>(sector_of(direction))];
  // (a count is taken away only as often as it was added: it never falls below 0)
  c = static_cast<std::uint16_t>(std::clamp(int{c} + count, 0, 0xffff));
  if (std::all_of(counts.begin(), counts.end(), [](std::uint16_t k) { return k == 0; }))
    counts_.erase(*cell);
}

void FlowMap::add(const SyncMessage& m, int count) {
  if (std::abs(m.v) >= params_.driving_speed)
    count_at({m.pose.x, m.pose.y}, m.v >= 0.0 ? m.pose.theta : m.pose.theta + std::numbers::pi,
             count);
}

void FlowMap::add_chord(const SyncMessage& a, const SyncMessage& b, int count) {
  const double dt = b.stamp - a.stamp;
  const Eigen::Vector2d from(a.pose.x, a.pose.y), at(b.pose.x, b.pose.y);
  const Eigen::Vector2d chord = at - from;
  const double length = chord.norm();
  if (!(dt > 0.0 && dt <= params_.chord_gap) || length < params_.chord_step) return;
  if (!planner_.line_of_sight(from, at)) return;
  const double direction = std::atan2(chord.y(), chord.x());
  // every chord_step from the first sync, neither end (each sync counts its own)
  for (double d = params_.chord_step; d < length - 1e-9; d += params_.chord_step)
    count_at(from + chord * (d / length), direction, count);
}

void FlowMap::learn(const SyncMessage& m) {
  SyncMessage slim = m;
  slim.path.clear();
  add(slim, 1);
  if (!syncs_.empty()) add_chord(syncs_.back(), slim, 1);
  syncs_.push_back(std::move(slim));
  if (syncs_.size() <= params_.history) return;
  add(syncs_[0], -1);
  add_chord(syncs_[0], syncs_[1], -1);
  syncs_.pop_front();
}

std::uint32_t FlowMap::count(const Eigen::Vector2d& p, double direction) const {
  const Counts* counts = counts_of(p);
  return counts ? (*counts)[static_cast<std::size_t>(sector_of(direction))] : 0;
}

std::optional<double> FlowMap::direction(const Eigen::Vector2d& p, double heading, double most_turn,
                                         int least) const {
  const Counts* held = counts_of(p);
  if (held == nullptr) return std::nullopt;
  const int n = kDirections;
  auto counts = [&](int s) {
    return static_cast<double>((*held)[static_cast<std::size_t>((s % n + n) % n)]);
  };
  int best = -1;
  double best_score = 0.0;
  for (int s = 0; s < n; ++s) {
    const double turn = std::remainder(sector_centre(s) - heading, 2.0 * std::numbers::pi);
    if (std::abs(turn) > most_turn || counts(s) < least) continue;
    const double score = counts(s) * 0.5 * (1.0 + std::cos(turn));
    if (score > best_score) {
      best_score = score;
      best = s;
    }
  }
  if (best < 0) return std::nullopt;
  // the mean direction of the sector and its neighbours, by their counts
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int s = best - 1; s <= best + 1; ++s) {
    const double c = sector_centre((s % n + n) % n);
    sum += counts(s) * Eigen::Vector2d(std::cos(c), std::sin(c));
  }
  return std::atan2(sum.y(), sum.x());
}

}  // namespace pss
