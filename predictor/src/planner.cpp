#include "pss/predictor/planner.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <utility>

#include "pss/predictor/planner_cache.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

namespace {

constexpr std::uint32_t kUnreached = std::numeric_limits<std::uint32_t>::max();
// integer cost units per cell length: half of a straight move through a clearance-free cell
// costs kHalfUnits, so a straight move costs 2 * kHalfUnits
constexpr double kHalfUnits = 500.0;
constexpr double kInf = std::numeric_limits<double>::infinity();
// the largest clearance_weight whose move costs still fit the 16-bit half costs
constexpr double kMaxClearanceWeight = 60.0;

// the 8 moves: 4 straight, then 4 diagonal
constexpr std::array<int, 8> kDx = {1, -1, 0, 0, 1, -1, 1, -1};
constexpr std::array<int, 8> kDy = {0, 0, 1, -1, 1, 1, -1, -1};

std::string format_point(const Eigen::Vector2d& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

}  // namespace

namespace detail {

// Per cell of the padded grid (one blocked cell of padding all around, so that neighbour
// lookups need no bounds checks): the half costs of moves through it and which moves it allows.
struct MoveCell {
  std::uint16_t half_straight = 0;
  std::uint16_t half_diagonal = 0;
  std::uint8_t moves = 0;  // bit i: move (kDx[i], kDy[i]) allowed
};

struct PlannerMap {
  OccupancyGrid raw;       // the grid projected from the model
  OccupancyGrid inflated;  // occupied = not free for the planner
  double inflation = 0.0;
  double metres_per_unit = 0.0;
  int width = 0, height = 0, padded_width = 0;
  std::array<std::ptrdiff_t, 8> offset{};
  std::vector<MoveCell> cells;  // padded
  std::uint32_t max_move_cost = 0;

  std::size_t padded(Cell c) const {
    return static_cast<std::size_t>(c.y + 1) * padded_width + static_cast<std::size_t>(c.x + 1);
  }
  Cell unpadded(std::size_t i) const {
    return {static_cast<int>(i % padded_width) - 1, static_cast<int>(i / padded_width) - 1};
  }
  bool free(Cell c) const { return !inflated.blocked(c); }

  // the free cell nearest to p by centre distance, within max_distance of p
  std::optional<Cell> nearest_free(const Eigen::Vector2d& p, double max_distance) const {
    const Cell c = inflated.cell_of(p);
    if (free(c)) return c;
    const double cs = inflated.cell_size();
    std::optional<Cell> best;
    double best_d = max_distance;
    const int k_max = std::max(width, height) + 1;
    for (int k = 1; k <= k_max; ++k) {
      // every cell of ring k is at least (k - 0.5) cells from p
      if ((k - 0.5) * cs > best_d) break;
      for (int dy = -k; dy <= k; ++dy) {
        const int step = (dy == -k || dy == k) ? 1 : 2 * k;
        for (int dx = -k; dx <= k; dx += step) {
          const Cell n{c.x + dx, c.y + dy};
          if (!free(n)) continue;
          const double d = (inflated.center_of(n) - p).norm();
          if (d <= best_d && (!best || d < best_d)) {
            best = n;
            best_d = d;
          }
        }
      }
    }
    return best;
  }

  // the cell a robot at p starts its descent from: its own cell when free, else (inside the
  // inflation but not in an obstacle) the nearest free cell within inflation + 2 cells
  std::optional<Cell> start_cell(const Eigen::Vector2d& p) const {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return std::nullopt;
    const Cell c = raw.cell_of(p);
    if (raw.blocked(c)) return std::nullopt;
    return nearest_free(p, inflation + 2.0 * raw.cell_size());
  }
  // the same as an index of the padded grid
  std::optional<std::size_t> padded_start(const Eigen::Vector2d& p) const {
    const auto c = start_cell(p);
    return c ? std::optional<std::size_t>(padded(*c)) : std::nullopt;
  }

  std::uint32_t move_cost(std::size_t from, int move) const {
    const std::size_t to = from + offset[move];
    return move < 4 ? std::uint32_t{cells[from].half_straight} + cells[to].half_straight
                    : std::uint32_t{cells[from].half_diagonal} + cells[to].half_diagonal;
  }

  // supercover walk of the segment a-b in cell coordinates: false at the first blocked cell; a
  // segment through a cell corner must have both cells beside the corner free
  bool line_of_sight(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    const double cs = inflated.cell_size();
    const Eigen::Vector2d ua = (a - inflated.origin()) / cs, ub = (b - inflated.origin()) / cs;
    int x = static_cast<int>(std::floor(ua.x())), y = static_cast<int>(std::floor(ua.y()));
    const int xe = static_cast<int>(std::floor(ub.x())), ye = static_cast<int>(std::floor(ub.y()));
    if (!free({x, y})) return false;
    const double dx = ub.x() - ua.x(), dy = ub.y() - ua.y();
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    const double delta_x = dx != 0.0 ? 1.0 / std::abs(dx) : kInf;
    const double delta_y = dy != 0.0 ? 1.0 / std::abs(dy) : kInf;
    double t_x = dx != 0.0 ? (dx > 0 ? x + 1 - ua.x() : ua.x() - x) * delta_x : kInf;
    double t_y = dy != 0.0 ? (dy > 0 ? y + 1 - ua.y() : ua.y() - y) * delta_y : kInf;
    int steps = std::abs(xe - x) + std::abs(ye - y);
    constexpr double kCorner = 1e-9;  // crossings this close count as through the corner
    while (steps > 0) {
      // step along x or y, whichever boundary comes first, both through a corner; never past
      // the end cell (rounding)
      const bool can_x = x != xe, can_y = y != ye;
      const bool corner = can_x && can_y && std::abs(t_x - t_y) <= kCorner;
      if (corner) {
        if (!free({x + sx, y}) || !free({x, y + sy})) return false;
        x += sx;
        y += sy;
        t_x += delta_x;
        t_y += delta_y;
        steps -= 2;
      } else if (can_x && (!can_y || t_x < t_y)) {
        x += sx;
        t_x += delta_x;
        --steps;
      } else {
        y += sy;
        t_y += delta_y;
        --steps;
      }
      if (!free({x, y})) return false;
    }
    return true;
  }
};

}  // namespace detail

namespace {

double polyline_length(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

// Pulls the polyline taut from vertex `first` on: drops corners whose neighbours see each other
// and cuts every other corner v into two points on its legs, v + s (a - v) and v + s (b - v),
// as deep (largest s) as line of sight allows, until a pass gains less than 0.1 mm.
void tighten(const detail::PlannerMap& m, std::vector<Eigen::Vector2d>& path, std::size_t first) {
  constexpr int kMaxPasses = 24;
  constexpr double kMinGain = 1e-4;  // metres per pass
  double length = polyline_length(path);
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    // drop corners that are not needed
    for (std::size_t k = first; k + 1 < path.size(); ++k) {
      if (m.line_of_sight(path[k - 1], path[k + 1])) {
        path.erase(path.begin() + static_cast<std::ptrdiff_t>(k));
        --k;
      }
    }
    // cut the others (a is the previous corner as already cut: its leg to v is still clear)
    std::vector<Eigen::Vector2d> cut(path.begin(),
                                     path.begin() + static_cast<std::ptrdiff_t>(first));
    for (std::size_t k = first; k + 1 < path.size(); ++k) {
      const Eigen::Vector2d v = path[k], a = cut.back(), b = path[k + 1];
      double lo = 0.0, hi = 1.0;  // lo: a depth known to keep the cut in sight
      for (int it = 0; it < 10; ++it) {
        const double mid = 0.5 * (lo + hi);
        (m.line_of_sight(v + mid * (a - v), v + mid * (b - v)) ? lo : hi) = mid;
      }
      if (lo * std::min((a - v).norm(), (b - v).norm()) < 1e-4) {
        cut.push_back(v);  // pressed against an obstacle already
        continue;
      }
      cut.push_back(v + lo * (a - v));
      cut.push_back(v + lo * (b - v));
    }
    cut.push_back(path.back());
    path = std::move(cut);
    const double shorter = polyline_length(path);
    const bool done = length - shorter < kMinGain;
    length = shorter;
    if (done) break;
  }
  // a last clean-up of corners that are not needed
  for (std::size_t k = first; k + 1 < path.size(); ++k) {
    if (m.line_of_sight(path[k - 1], path[k + 1])) {
      path.erase(path.begin() + static_cast<std::ptrdiff_t>(k));
      --k;
    }
  }
}

// checks the goal and snaps it to the nearest free cell
Cell snap_goal(const detail::PlannerMap& m, const Eigen::Vector2d& goal) {
  if (!std::isfinite(goal.x()) || !std::isfinite(goal.y()))
    throw Error("planner: the goal is not a finite point");
  if (!m.inflated.in_bounds(m.inflated.cell_of(goal)))
    throw Error("planner: the goal " + format_point(goal) + " is outside the grid");
  const auto cell = m.nearest_free(goal, kInf);
  if (!cell) throw Error("planner: the grid has no free cell for the goal");
  return *cell;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// ValueFunction

ValueFunction::ValueFunction(std::shared_ptr<const detail::PlannerMap> map, Cell goal_cell,
                             Window window, std::vector<std::uint32_t> cost,
                             std::size_t reachable_count, std::uint32_t bound)
    : map_(std::move(map)),
      goal_cell_(goal_cell),
      goal_(map_->inflated.center_of(goal_cell)),
      padded_width_(static_cast<std::size_t>(map_->padded_width)),
      window_(window),
      cost_(std::move(cost)),
      reachable_count_(reachable_count),
      bound_(bound) {
  assert(cost_.size() == window_.width * window_.height);
}

double ValueFunction::bound() const {
  return complete() ? kInf : bound_ * map_->metres_per_unit;
}

double ValueFunction::value(Cell c) const {
  if (!map_->inflated.in_bounds(c)) return kInf;
  const std::uint32_t v = raw(map_->padded(c));
  return v == kUnreached ? kInf : v * map_->metres_per_unit;
}

double ValueFunction::value_at(const Eigen::Vector2d& p) const {
  const auto c = map_->start_cell(p);
  return c ? value(*c) : kInf;
}

bool ValueFunction::reachable(const Eigen::Vector2d& p) const {
  return std::isfinite(value_at(p));
}

std::size_t ValueFunction::bytes() const {
  return sizeof(*this) + cost_.capacity() * sizeof(std::uint32_t);
}

// ---------------------------------------------------------------------------------------------
// ValueIterationPlanner

// The grids computations run in, kept between them: every value kUnreached and every bucket
// empty while idle.
struct ValueIterationPlanner::Scratch {
  struct Grid {
    std::vector<std::uint32_t> cost;                  // per cell of the padded grid
    std::vector<std::vector<std::uint32_t>> buckets;  // the bucket queue
  };
  std::mutex mutex;
  std::vector<std::unique_ptr<Grid>> idle;
};

ValueIterationPlanner::ValueIterationPlanner(const World& world, PlannerParams params)
    : params_(params), scratch_(std::make_unique<Scratch>()) {
  // check the parameters
  const auto bad = [](const char* what) { throw Error(std::string("planner: ") + what); };
  if (!std::isfinite(params_.inflation)) bad("inflation must be a finite number");
  if (!std::isfinite(params_.clearance_range) || params_.clearance_range < 0.0)
    bad("clearance_range must be a non-negative number");
  if (!std::isfinite(params_.clearance_weight) || params_.clearance_weight < 0.0 ||
      params_.clearance_weight > kMaxClearanceWeight)
    bad("clearance_weight must be between 0 and 60");
  if (!std::isfinite(params_.lookahead) || params_.lookahead <= 0.0)
    bad("lookahead must be a positive number");
  if (!std::isfinite(params_.bounded_margin) || params_.bounded_margin <= 0.0)
    bad("bounded_margin must be positive");
  if (!std::isfinite(params_.cache_budget_mib) || params_.cache_budget_mib < 0.0)
    bad("cache_budget_mib must be a non-negative number");

  auto map = std::make_shared<detail::PlannerMap>();
  const OccupancyGrid& raw = world.grid();
  const DistanceMap& distance = world.distance_map();
  const double cs = raw.cell_size();
  map->raw = raw;
  map->inflation = params_.inflation < 0.0 ? world.robot().radius : params_.inflation;
  map->metres_per_unit = cs / (2.0 * kHalfUnits);
  map->width = raw.width();
  map->height = raw.height();
  map->padded_width = raw.width() + 2;
  for (int m = 0; m < 8; ++m) map->offset[m] = kDy[m] * std::ptrdiff_t{map->padded_width} + kDx[m];

  // inflate: free when the centre is inflation + 0.21 cell from every occupied centre
  const double free_distance = map->inflation + 0.5 * (std::sqrt(2.0) - 1.0) * cs;
  map->inflated = OccupancyGrid(raw.origin(), cs, raw.width(), raw.height());
  for (int y = 0; y < raw.height(); ++y) {
    for (int x = 0; x < raw.width(); ++x) {
      const Cell c{x, y};
      if (raw.occupied(c) || distance.distance(c) < free_distance) map->inflated.set_occupied(c);
    }
  }

  // half move costs: weighted by 1 + the clearance term of the cell
  map->cells.assign(static_cast<std::size_t>(raw.width() + 2) * (raw.height() + 2), {});
  for (int y = 0; y < raw.height(); ++y) {
    for (int x = 0; x < raw.width(); ++x) {
      const Cell c{x, y};
      if (!map->free(c)) continue;
      const double beyond = std::max(0.0, double{distance.distance(c)} - map->inflation);
      const double clearance =
          params_.clearance_range > 0.0
              ? params_.clearance_weight * std::max(0.0, 1.0 - beyond / params_.clearance_range)
              : 0.0;
      detail::MoveCell& m = map->cells[map->padded(c)];
      m.half_straight = static_cast<std::uint16_t>(std::lround(kHalfUnits * (1.0 + clearance)));
      m.half_diagonal =
          static_cast<std::uint16_t>(std::lround(kHalfUnits * std::sqrt(2.0) * (1.0 + clearance)));
      // allowed moves: into a free cell; diagonals only with both cells beside them free
      for (int k = 0; k < 8; ++k) {
        const Cell n{x + kDx[k], y + kDy[k]};
        if (!map->free(n)) continue;
        if (k >= 4 && (!map->free({x + kDx[k], y}) || !map->free({x, y + kDy[k]}))) continue;
        m.moves |= static_cast<std::uint8_t>(1u << k);
      }
      map->max_move_cost = std::max(map->max_move_cost, 2u * m.half_diagonal);
    }
  }
  map_ = std::move(map);
  cache_ = std::make_unique<ValueFunctionCache>(
      static_cast<std::size_t>(params_.cache_budget_mib * 1024.0 * 1024.0), params_.bounded_margin);
}

ValueIterationPlanner::~ValueIterationPlanner() = default;

const OccupancyGrid& ValueIterationPlanner::inflated_grid() const {
  return map_->inflated;
}

double ValueIterationPlanner::inflation() const {
  return map_->inflation;
}

namespace {

// Dijkstra from the goal cell with a circular bucket queue (all move costs are integers in
// [1, max_move_cost], so max_move_cost + 1 buckets hold every pending value). With a start
// cell, it stops once every cell up to the start's value plus the margin is settled and clears
// the values beyond; `bound` tells where it stopped (kUnbounded: it ran to completion). It runs
// in `scratch` and leaves it as it found it (every value kUnreached, every bucket empty); the
// values it gives are those of the rectangle of the cells it settled.
struct Settled {
  ValueFunction::Window window;
  std::vector<std::uint32_t> cost;  // of the window, row by row
  std::size_t count = 0;            // the cells settled
  std::uint32_t bound = ValueFunction::kUnbounded;
};

Settled dijkstra(const detail::PlannerMap& m, Cell goal_cell, std::optional<std::size_t> start_cell,
                 double margin_m, std::vector<std::uint32_t>& cost,
                 std::vector<std::vector<std::uint32_t>>& buckets) {
  assert(cost.size() == m.cells.size());
  std::size_t bucket_count = 1;
  while (bucket_count <= m.max_move_cost) bucket_count *= 2;
  const std::size_t mask = bucket_count - 1;
  if (buckets.size() < bucket_count) buckets.resize(bucket_count);
  const auto pw = static_cast<std::size_t>(m.padded_width);
  const auto start = static_cast<std::uint32_t>(m.padded(goal_cell));
  cost[start] = 0;
  buckets[0].push_back(start);
  std::size_t pending = 1;
  Settled out;
  // the settled cells' rectangle
  std::size_t x_lo = start % pw, x_hi = x_lo, y_lo = start / pw, y_hi = y_lo;
  for (std::uint32_t current = 0; pending > 0; ++current) {
    if (current > out.bound) break;
    std::vector<std::uint32_t>& bucket = buckets[current & mask];
    // cells pushed while this bucket is scanned land in other buckets (costs are >= 1)
    for (std::size_t b = 0; b < bucket.size(); ++b) {
      const std::uint32_t i = bucket[b];
      if (cost[i] != current) continue;  // superseded by a cheaper entry
      ++out.count;
      x_lo = std::min<std::size_t>(x_lo, i % pw);
      x_hi = std::max<std::size_t>(x_hi, i % pw);
      y_lo = std::min<std::size_t>(y_lo, i / pw);
      y_hi = std::max<std::size_t>(y_hi, i / pw);
      if (start_cell && i == *start_cell && out.bound == ValueFunction::kUnbounded) {
        const double value_m = current * m.metres_per_unit;
        const double extra = std::max(margin_m, 0.5 * value_m) / m.metres_per_unit;
        out.bound = static_cast<std::uint32_t>(
            std::min<double>(current + extra, ValueFunction::kUnbounded - 1.0));
      }
      const detail::MoveCell& c = m.cells[i];
      for (unsigned bits = c.moves; bits != 0; bits &= bits - 1) {
        const int k = std::countr_zero(bits);
        const auto n = static_cast<std::uint32_t>(i + m.offset[k]);
        const std::uint32_t half = k < 4 ? c.half_straight + m.cells[n].half_straight
                                         : c.half_diagonal + m.cells[n].half_diagonal;
        const std::uint32_t value = current + half;
        if (value < cost[n]) {
          cost[n] = value;
          buckets[value & mask].push_back(n);
          ++pending;
        }
      }
    }
    pending -= bucket.size();
    bucket.clear();
  }
  for (auto& bucket : buckets) bucket.clear();  // those beyond the bound

  // the settled rectangle's values (stopped at the bound, values beyond it are not final, so
  // they are not values at all); then the scratch reset where values were written: into the
  // settled cells and their neighbours, none of them padding (it allows no moves)
  out.window = {x_lo, y_lo, x_hi - x_lo + 1, y_hi - y_lo + 1};
  out.cost.resize(out.window.width * out.window.height);
  for (std::size_t y = y_lo; y <= y_hi; ++y) {
    const std::uint32_t* row = cost.data() + y * pw + x_lo;
    std::uint32_t* into = out.cost.data() + (y - y_lo) * out.window.width;
    for (std::size_t x = 0; x < out.window.width; ++x)
      into[x] = row[x] > out.bound ? kUnreached : row[x];
  }
  assert(x_lo >= 1 && y_lo >= 1 && x_hi + 2 <= pw && (y_hi + 2) * pw <= cost.size());
  for (std::size_t y = y_lo - 1; y <= y_hi + 1; ++y)
    std::fill_n(cost.begin() + static_cast<std::ptrdiff_t>(y * pw + x_lo - 1), x_hi - x_lo + 3,
                kUnreached);
  return out;
}

}  // namespace

std::unique_ptr<ValueFunction> ValueIterationPlanner::compute(
    Cell goal_cell, std::optional<std::size_t> start) const {
  // an idle scratch grid, or a new one
  std::unique_ptr<Scratch::Grid> grid;
  {
    std::lock_guard lock(scratch_->mutex);
    if (!scratch_->idle.empty()) {
      grid = std::move(scratch_->idle.back());
      scratch_->idle.pop_back();
    }
  }
  if (!grid) {
    grid = std::make_unique<Scratch::Grid>();
    grid->cost.assign(map_->cells.size(), kUnreached);
  }
  Settled settled =
      dijkstra(*map_, goal_cell, start, params_.bounded_margin, grid->cost, grid->buckets);
  {
    std::lock_guard lock(scratch_->mutex);
    scratch_->idle.push_back(std::move(grid));
  }
  return std::make_unique<ValueFunction>(map_, goal_cell, settled.window, std::move(settled.cost),
                                         settled.count, settled.bound);
}

std::shared_ptr<const ValueFunction> ValueIterationPlanner::compute_value_function(
    const Eigen::Vector2d& goal) const {
  return compute(snap_goal(*map_, goal), std::nullopt);
}

std::shared_ptr<const ValueFunction> ValueIterationPlanner::compute_value_function(
    const Eigen::Vector2d& goal, const Eigen::Vector2d& from) const {
  return compute(snap_goal(*map_, goal), map_->padded_start(from));
}

std::shared_ptr<const ValueFunction> ValueIterationPlanner::value_function(
    const Eigen::Vector2d& goal) const {
  return cached(goal, nullptr);
}

std::shared_ptr<const ValueFunction> ValueIterationPlanner::value_function(
    const Eigen::Vector2d& goal, const Eigen::Vector2d& from) const {
  return cached(goal, &from);
}

std::shared_ptr<const ValueFunction> ValueIterationPlanner::cached(
    const Eigen::Vector2d& goal, const Eigen::Vector2d* from) const {
  // the goal cell's, from the cache; else computed outside the cache's lock, so that other goals
  // are served meanwhile
  const Cell goal_cell = snap_goal(*map_, goal);
  const std::size_t key = map_->padded(goal_cell);
  if (auto vf = cache_->find(key, from)) return vf;
  return cache_->insert(
      key, from, compute(goal_cell, from != nullptr ? map_->padded_start(*from) : std::nullopt));
}

ValueIterationPlanner::CacheStats ValueIterationPlanner::cache_stats() const {
  return cache_->stats();
}

std::vector<Cell> ValueIterationPlanner::descent(const ValueFunction& vf,
                                                 const Eigen::Vector2d& from) const {
  return descent_within(vf, from, kInf);
}

std::vector<Cell> ValueIterationPlanner::descent_within(const ValueFunction& vf,
                                                        const Eigen::Vector2d& from,
                                                        double max_distance) const {
  const detail::PlannerMap& m = *map_;
  const auto start = m.start_cell(from);
  if (!start) return {};
  std::size_t i = m.padded(*start);
  if (vf.raw(i) == kUnreached) return {};
  // follow the move that attains the Bellman minimum; values fall strictly, so it ends
  const std::size_t goal = m.padded(vf.goal_cell());
  std::vector<Cell> path{*start};
  while (i != goal) {
    std::size_t best = i;
    std::uint64_t best_total = std::numeric_limits<std::uint64_t>::max();
    for (unsigned bits = m.cells[i].moves; bits != 0; bits &= bits - 1) {
      const int k = std::countr_zero(bits);
      const std::size_t n = i + m.offset[k];
      if (vf.raw(n) == kUnreached) continue;
      const std::uint64_t total = std::uint64_t{vf.raw(n)} + m.move_cost(i, k);
      if (total < best_total) {
        best_total = total;
        best = n;
      }
    }
    assert(best != i && vf.raw(best) < vf.raw(i));
    i = best;
    path.push_back(m.unpadded(i));
    if ((m.inflated.center_of(path.back()) - from).norm() > max_distance) break;
  }
  return path;
}

bool ValueIterationPlanner::line_of_sight(const Eigen::Vector2d& a,
                                          const Eigen::Vector2d& b) const {
  return map_->line_of_sight(a, b);
}

double ValueIterationPlanner::step_cost(Cell a, Cell b) const {
  const int dx = b.x - a.x, dy = b.y - a.y;
  if (!map_->free(a) || !map_->free(b) || std::abs(dx) > 1 || std::abs(dy) > 1) return kInf;
  for (int k = 0; k < 8; ++k) {
    if (kDx[k] != dx || kDy[k] != dy) continue;
    const std::size_t i = map_->padded(a);
    if ((map_->cells[i].moves & (1u << k)) == 0) return kInf;
    return map_->move_cost(i, k) * map_->metres_per_unit;
  }
  return kInf;  // a == b
}

std::optional<Cell> ValueIterationPlanner::nearest_free_cell(const Eigen::Vector2d& p,
                                                             double max_distance) const {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return std::nullopt;
  return map_->nearest_free(p, max_distance);
}

ValueIterationPlanner::Plan ValueIterationPlanner::plan(const Eigen::Vector2d& from,
                                                        const Eigen::Vector2d& goal) const {
  return plan(*value_function(goal, from), from, goal);
}

ValueIterationPlanner::Plan ValueIterationPlanner::plan(const ValueFunction& vf,
                                                        const Eigen::Vector2d& from,
                                                        const Eigen::Vector2d& goal) const {
  const detail::PlannerMap& m = *map_;
  const std::vector<Cell> cells = descent(vf, from);
  if (cells.empty()) return {};

  // the staircase: from, the cell centres, the goal (itself when in the goal cell)
  std::vector<Eigen::Vector2d> stairs;
  stairs.reserve(cells.size() + 2);
  stairs.push_back(from);
  for (const Cell& c : cells) stairs.push_back(m.inflated.center_of(c));
  const bool goal_in_cell = std::isfinite(goal.x()) && std::isfinite(goal.y()) &&
                            m.inflated.cell_of(goal) == vf.goal_cell();
  stairs.push_back(goal_in_cell ? goal : vf.goal());

  // string pulling: from each corner, go to the farthest staircase point still in sight; a start
  // inside the inflation first runs straight to its free cell
  Plan plan;
  plan.reachable = true;
  plan.path.push_back(from);
  std::size_t anchor = m.free(m.inflated.cell_of(from)) ? 0 : 1;
  if (anchor == 1) plan.path.push_back(stairs[1]);
  while (anchor + 1 < stairs.size()) {
    std::size_t next = anchor + 1;
    while (next + 1 < stairs.size() && m.line_of_sight(stairs[anchor], stairs[next + 1])) ++next;
    plan.path.push_back(stairs[next]);
    anchor = next;
  }

  // tighten into the taut string around the inflated obstacles
  tighten(m, plan.path, m.free(m.inflated.cell_of(from)) ? 1 : 2);

  plan.length = polyline_length(plan.path);
  return plan;
}

std::optional<Eigen::Vector2d> ValueIterationPlanner::target(
    const ValueFunction& vf, const Eigen::Vector2d& from, std::optional<double> lookahead) const {
  const double reach = lookahead.value_or(params_.lookahead);
  const detail::PlannerMap& m = *map_;
  const auto start = m.start_cell(from);
  if (!start || vf.raw(m.padded(*start)) == kUnreached) return std::nullopt;
  // from inside the inflation: first out of it
  if (*start != m.inflated.cell_of(from)) return m.inflated.center_of(*start);

  // the descent path within the look-ahead (up to where it first leaves it)
  const std::vector<Cell> cells = descent_within(vf, from, reach);
  std::vector<Eigen::Vector2d> ahead;
  for (const Cell& c : cells) {
    const Eigen::Vector2d p = m.inflated.center_of(c);
    if ((p - from).norm() > reach) break;
    ahead.push_back(p);
  }
  // the farthest of them in sight (the own cell's centre always is)
  for (auto it = ahead.rbegin(); it != ahead.rend(); ++it) {
    if (m.line_of_sight(from, *it)) return *it;
  }
  return m.inflated.center_of(*start);
}

}  // namespace pss
