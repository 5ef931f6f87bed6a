// The path planner (paper 3.3): value iteration over the grid projected from the 3D model. The
// goal cell is 0, every free cell takes the value of its best free neighbour plus the cost of
// moving there; steepest descent in the converged value function is the shortest path, and the
// intermediate "target location" handed to the collision avoidance is the farthest point of that
// path in line of sight.
//
// The grid: obstacles are grown by the robot radius (PlannerParams::inflation). A cell is free
// in the inflated grid when its centre is at least inflation + (sqrt(2) - 1) / 2 cells from every
// occupied cell centre; the extra 0.21 cell makes every point of a free cell at least
// inflation - cell / 2 from every occupied cell centre, so any segment that only crosses free
// cells keeps the robot clear of the walls.
//
// Costs: 8-connected, cell distances (1 straight, sqrt(2) diagonal; a diagonal move needs both
// cells beside it free, so paths never cut blocked corners), each half of a move weighted by
// 1 + clearance of the cell it lies in, where the clearance term is clearance_weight at the
// inflated obstacle's edge falling linearly to 0 at clearance_range beyond it. The fixpoint is
// computed in one pass in Dijkstra order with integer costs (a bucket queue, Dial's algorithm),
// which reaches the same values as iterating to convergence; values are exact sums of the
// integer move costs, so the Bellman equation holds exactly.
//
// Goals: a goal cell that is not free snaps to the nearest free cell (by centre distance); value
// functions are cached per goal cell, so ValueFunction::goal() is that cell's centre. The cache's
// budget counts every value function it handed out that is still alive, in the cache or only
// held by a predictor: the least recently used cached ones go while the total exceeds it (the
// newest stays), and a value function still held elsewhere is handed out again rather than
// computed twice; one nobody holds is freed at once, whatever the cache still knows of it.
//
// Storage: a value function keeps the values of the smallest rectangle of cells holding every
// cell it settled (outside it every cell is unreachable), so a bounded one costs memory and time
// in proportion to the region it settles, not to the building: each computation runs in a
// scratch grid of the whole map that the planner keeps (one per computation running at once,
// 4 bytes a cell) and resets only where it wrote. Starts: a
// start on a free cell descends from there; a start inside the inflation (but not in an obstacle
// cell of the un-inflated grid) snaps to the nearest free cell within inflation + 2 cells and the
// path first runs there; a start in an obstacle cell or outside the grid cannot reach anything.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "pss/predictor/occupancy_grid.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

struct PlannerParams {
  double inflation = -1.0;  // obstacle growth in metres; < 0: the robot radius
  double clearance_range =
      0.6;  // metres beyond the inflated obstacles within which moving costs extra
  double clearance_weight =
      2.0;  // extra cost factor at the inflated obstacle's edge, falling to 0 at clearance_range
  double lookahead = 3.0;  // metres: the intermediate target is the farthest path point in line of
                           // sight within this
  double cache_budget_mib = 64.0;  // budget of the value functions alive, cached or in use
  double bounded_margin = 12.0;    // metres beyond a start's value a bounded value function covers
};

class ValueFunctionCache;

namespace detail {
struct PlannerMap;  // the inflated grid and move costs, shared by the planner and its value
                    // functions
}

// The converged values for one goal. Immutable once computed; shared by all robots with the same
// goal (the planner's cache hands out shared pointers).
class ValueFunction {
 public:
  const Eigen::Vector2d& goal() const {
    return goal_;
  }  // the goal as snapped to a free cell (its centre)
  Cell goal_cell() const { return goal_cell_; }
  // whether a robot at p can reach the goal (p is snapped like a start, see the file comment)
  bool reachable(const Eigen::Vector2d& p) const;
  double value(
      Cell c) const;  // metres of weighted path; +infinity where unreachable, blocked or outside
  // the value of the cell p snaps to as a start; +infinity when p cannot reach the goal
  double value_at(const Eigen::Vector2d& p) const;
  std::size_t bytes() const;
  // cells whose value is finite (the goal's connected free region)
  std::size_t reachable_count() const { return reachable_count_; }
  // false when the computation stopped at a bound (see ValueIterationPlanner::value_function
  // with a start): then cells whose value would exceed bound() are +infinity too
  bool complete() const { return bound_ == kUnbounded; }
  double bound() const;  // metres; +infinity when complete

  // internal: built by ValueIterationPlanner
  // the rectangle of the padded grid whose values are kept (columns x0.., rows y0..)
  struct Window {
    std::size_t x0 = 0, y0 = 0, width = 0, height = 0;
  };
  ValueFunction(std::shared_ptr<const detail::PlannerMap> map, Cell goal_cell, Window window,
                std::vector<std::uint32_t> cost, std::size_t reachable_count,
                std::uint32_t bound = kUnbounded);
  static constexpr std::uint32_t kUnbounded = 0xFFFFFFFFu;
  static constexpr std::uint32_t kUnreached = 0xFFFFFFFFu;
  // the integer cost of a cell of the padded grid, kUnreached outside the window
  std::uint32_t raw(std::size_t padded_index) const {
    // (unsigned: a column or row before the window wraps round to beyond it)
    const std::size_t x = padded_index % padded_width_ - window_.x0;
    const std::size_t y = padded_index / padded_width_ - window_.y0;
    if (x >= window_.width || y >= window_.height) return kUnreached;
    return cost_[y * window_.width + x];
  }
  const Window& window() const { return window_; }

 private:
  std::shared_ptr<const detail::PlannerMap> map_;
  Cell goal_cell_;
  Eigen::Vector2d goal_;
  std::size_t padded_width_ = 0;
  Window window_;
  std::vector<std::uint32_t> cost_;  // integer cost per cell of the window, row by row
  std::size_t reachable_count_ = 0;
  std::uint32_t bound_ = kUnbounded;  // in the integer cost units
};

class ValueIterationPlanner {
 public:
  explicit ValueIterationPlanner(const World& world, PlannerParams params = {});
  ~ValueIterationPlanner();
  ValueIterationPlanner(const ValueIterationPlanner&) = delete;
  ValueIterationPlanner& operator=(const ValueIterationPlanner&) = delete;

  // Cached per goal cell (see the file comment on the budget), thread-safe; throws pss::Error for a
  // non-finite goal or one outside the grid, or when the grid has no free cell at all.
  std::shared_ptr<const ValueFunction> value_function(const Eigen::Vector2d& goal) const;
  // The same for a robot at `from`: the computation stops once every cell up to
  // V(from) + max(bounded_margin, V(from) / 2) is settled, which is what a robot descending from
  // `from` can use (a new goal a few metres ahead settles a small disc, not the whole
  // building). A cached value function serves when it covers `from` with half that margin to
  // spare; otherwise a larger one replaces it. When `from` cannot reach the goal the
  // computation runs to completion.
  std::shared_ptr<const ValueFunction> value_function(const Eigen::Vector2d& goal,
                                                      const Eigen::Vector2d& from) const;
  // The same without the cache (what value_function computes on a miss).
  std::shared_ptr<const ValueFunction> compute_value_function(const Eigen::Vector2d& goal) const;
  std::shared_ptr<const ValueFunction> compute_value_function(const Eigen::Vector2d& goal,
                                                              const Eigen::Vector2d& from) const;

  struct Plan {
    bool reachable = false;
    std::vector<Eigen::Vector2d> path;
    double length = 0.0;
  };
  // Steepest descent from `from` to the snapped goal, simplified by line of sight over the
  // inflated grid (string pulling); path starts at `from` and ends at the snapped goal (the goal
  // itself when its cell is free, else the centre of the cell it snapped to); length = Euclidean
  // polyline length. Unreachable: reachable = false, empty path, length 0.
  Plan plan(const Eigen::Vector2d& from, const Eigen::Vector2d& goal) const;
  Plan plan(const ValueFunction& vf, const Eigen::Vector2d& from,
            const Eigen::Vector2d& goal) const;

  // The intermediate target handed to the collision avoidance (3.3): the farthest point of the
  // descent path from `from` that is in line of sight (through free inflated-grid cells) and
  // within params.lookahead; nullopt when `from` cannot reach the goal. From a start inside the
  // inflation, the target is the free cell it snaps to.
  // `lookahead` (metres) instead of params.lookahead when given.
  std::optional<Eigen::Vector2d> target(const ValueFunction& vf, const Eigen::Vector2d& from,
                                        std::optional<double> lookahead = {}) const;

  // The raw steepest-descent cell path from the cell `from` snaps to down to the goal cell
  // (empty when unreachable).
  std::vector<Cell> descent(const ValueFunction& vf, const Eigen::Vector2d& from) const;
  // The same, ending at the first cell whose centre is farther than max_distance from `from`.
  std::vector<Cell> descent_within(const ValueFunction& vf, const Eigen::Vector2d& from,
                                   double max_distance) const;
  // Whether the segment a-b only crosses free cells of the inflated grid.
  bool line_of_sight(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;
  // The cost in metres of the move between 8-neighbours a and b; +infinity when the move is not
  // allowed (a blocked cell, a cut corner, not neighbours). Values satisfy
  // V(c) = min over neighbours n of V(n) + step_cost(c, n) on every reachable non-goal cell.
  double step_cost(Cell a, Cell b) const;
  // The free cell nearest to p (by centre distance) within max_distance metres of p's cell
  // centre; p's own cell when it is free.
  std::optional<Cell> nearest_free_cell(const Eigen::Vector2d& p, double max_distance) const;

  const OccupancyGrid& inflated_grid() const;
  const PlannerParams& params() const { return params_; }
  double inflation() const;  // the resolved inflation in metres

  struct CacheStats {
    std::size_t entries = 0;      // value functions in the cache
    std::size_t bytes = 0;        // their size
    std::size_t alive = 0;        // value functions handed out and still alive, cached or not
    std::size_t alive_bytes = 0;  // their size: what the budget bounds
    std::size_t hits = 0;
    std::size_t misses = 0;
  };
  CacheStats cache_stats() const;

 private:
  std::shared_ptr<const ValueFunction> cached(const Eigen::Vector2d& goal,
                                              const Eigen::Vector2d* from) const;
  // a value function computed from the goal cell, stopping once `start` (a padded index) is
  // settled with the margin to spare when there is one
  std::unique_ptr<ValueFunction> compute(Cell goal_cell, std::optional<std::size_t> start) const;
  PlannerParams params_;
  std::shared_ptr<const detail::PlannerMap> map_;
  std::unique_ptr<ValueFunctionCache> cache_;
  struct Scratch;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace pss
