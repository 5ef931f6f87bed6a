#include "pss/predictor/log_import.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>

#include "pss/predictor/rng.hpp"

namespace pss {

namespace {

// b in the frame of a: a^-1 * b
Pose2 relative(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.theta), s = std::sin(a.theta);
  const double dx = b.x - a.x, dy = b.y - a.y;
  return {c * dx + s * dy, -s * dx + c * dy, wrap_angle(b.theta - a.theta)};
}

// a * r
Pose2 compose(const Pose2& a, const Pose2& r) {
  const double c = std::cos(a.theta), s = std::sin(a.theta);
  return {a.x + c * r.x - s * r.y, a.y + s * r.x + c * r.y, wrap_angle(a.theta + r.theta)};
}

Pose2 lerp(const Pose2& a, const Pose2& b, double f) {
  return {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
          wrap_angle(a.theta + f * wrap_angle(b.theta - a.theta))};
}

// the pose of a time-ordered track at t, clamped to its ends
Pose2 track_at(const std::vector<TimedPose>& track, double t) {
  assert(!track.empty());
  if (t <= track.front().t) return track.front().pose;
  if (t >= track.back().t) return track.back().pose;
  const auto hi = std::upper_bound(track.begin(), track.end(), t,
                                   [](double v, const TimedPose& p) { return v < p.t; });
  const auto lo = hi - 1;
  const double span = hi->t - lo->t;
  return lerp(lo->pose, hi->pose, span > 0.0 ? (t - lo->t) / span : 1.0);
}

// Indices of a longest subsequence of `t` that increases (strictly, or not decreasing when
// `ties`), by patience sorting: O(n log n).
std::vector<std::size_t> longest_increasing(const std::vector<double>& t, bool ties) {
  std::vector<std::size_t> tails;  // index of the smallest tail of each length
  std::vector<std::ptrdiff_t> previous(t.size(), -1);
  for (std::size_t i = 0; i < t.size(); ++i) {
    auto before = [&](std::size_t j, double v) { return ties ? t[j] <= v : t[j] < v; };
    const auto pos = std::partition_point(tails.begin(), tails.end(),
                                          [&](std::size_t j) { return before(j, t[i]); });
    if (pos != tails.begin()) previous[i] = static_cast<std::ptrdiff_t>(*(pos - 1));
    if (pos == tails.end())
      tails.push_back(i);
    else
      *pos = i;
  }
  std::vector<std::size_t> out;
  for (auto i = tails.empty() ? -1 : static_cast<std::ptrdiff_t>(tails.back()); i >= 0;
       i = previous[static_cast<std::size_t>(i)])
    out.push_back(static_cast<std::size_t>(i));
  std::reverse(out.begin(), out.end());
  return out;
}

// how much the robot moved between two poses, for spreading a correction: metres, a turn
// counted as the arc of a point 0.2 m from the centre, and a little for the time that passed
// so that a correction while standing still is spread over time
double motion(const Pose2& a, const Pose2& b, double dt) {
  constexpr double kTurnArm = 0.2;        // m
  constexpr double kStandingRate = 0.01;  // m/s
  return std::hypot(b.x - a.x, b.y - a.y) + kTurnArm * std::abs(wrap_angle(b.theta - a.theta)) +
         kStandingRate * dt;
}

// the longest gap between two odometry lines that still shapes an interval
constexpr double kMaxOdometryGap = 2.0;  // s

}  // namespace

DenseTrajectory::DenseTrajectory(std::vector<TimedPose> corrected,
                                 std::vector<OdometryPose> odometry) {
  if (corrected.empty()) throw Error("no corrected poses");

  // corrected poses in strictly increasing time
  {
    std::vector<double> t;
    for (const auto& c : corrected) t.push_back(c.t);
    for (std::size_t i : longest_increasing(t, false)) corrected_.push_back(corrected[i]);
    stats_.corrected_kept = corrected_.size();
    stats_.corrected_dropped = corrected.size() - corrected_.size();
  }

  // the odometry as one continuous chain: increments between lines, none across a rebasing
  std::vector<TimedPose> chain;
  {
    std::vector<TimedPose> all;
    Pose2 chained, previous;
    for (std::size_t i = 0; i < odometry.size(); ++i) {
      const auto& o = odometry[i];
      if (i == 0) {
        chained = o.pose;
      } else if (!o.reset) {
        chained = compose(chained, relative(previous, o.pose));
      }
      previous = o.pose;
      all.push_back({o.t, chained});
    }
    // a jittery clock: keep the longest run of stamps that does not go back
    std::vector<double> t;
    for (const auto& a : all) t.push_back(a.t);
    for (std::size_t i : longest_increasing(t, true)) chain.push_back(all[i]);
    stats_.odometry_kept = chain.size();
    stats_.odometry_dropped = all.size() - chain.size();
  }

  // between two corrected poses: the odometry's shape, its drift across the interval removed
  for (std::size_t k = 0; k + 1 < corrected_.size(); ++k) {
    const TimedPose& a = corrected_[k];
    const TimedPose& b = corrected_[k + 1];
    knots_.push_back(a);
    // the odometry lines of the interval, and whether they cover it without a long gap
    const auto first = std::upper_bound(chain.begin(), chain.end(), a.t,
                                        [](double v, const TimedPose& p) { return v < p.t; });
    const auto last = std::lower_bound(chain.begin(), chain.end(), b.t,
                                       [](const TimedPose& p, double v) { return p.t < v; });
    bool covered = !chain.empty() && chain.front().t <= a.t && chain.back().t >= b.t;
    if (covered) {
      double t = a.t;
      for (auto it = first; it != last; ++it) {
        covered = covered && it->t - t <= kMaxOdometryGap;
        t = it->t;
      }
      covered = covered && b.t - t <= kMaxOdometryGap;
    }
    if (!covered) {
      ++stats_.intervals_without_odometry;
      continue;  // a straight line from a to b
    }

    // the odometry relative to its pose at a, carried by the corrected pose a
    const Pose2 start = track_at(chain, a.t);
    std::vector<TimedPose> shaped;
    std::vector<double> moved;
    double total = 0.0;
    Pose2 before = start;
    double t_before = a.t;
    for (auto it = first; it != last; ++it) {
      total += motion(before, it->pose, it->t - t_before);
      before = it->pose;
      t_before = it->t;
      shaped.push_back({it->t, compose(a.pose, relative(start, it->pose))});
      moved.push_back(total);
    }
    const Pose2 end_chain = track_at(chain, b.t);
    total += motion(before, end_chain, b.t - t_before);
    const Pose2 end = compose(a.pose, relative(start, end_chain));

    // the drift: where the odometry ends against the corrected pose b, spread by motion
    const double ex = b.pose.x - end.x, ey = b.pose.y - end.y;
    const double et = wrap_angle(b.pose.theta - end.theta);
    stats_.max_correction = std::max(stats_.max_correction, std::hypot(ex, ey));
    for (std::size_t i = 0; i < shaped.size(); ++i) {
      if (!(shaped[i].t > a.t && shaped[i].t < b.t)) continue;
      const double f = total > 0.0 ? moved[i] / total : 0.0;
      Pose2 p = shaped[i].pose;
      knots_.push_back({shaped[i].t, {p.x + f * ex, p.y + f * ey, wrap_angle(p.theta + f * et)}});
    }
  }
  knots_.push_back(corrected_.back());
}

Pose2 DenseTrajectory::at(double t) const {
  return track_at(knots_, t);
}

std::vector<TruthSample> DenseTrajectory::sample(double rate) const {
  assert(rate > 0.0);
  const double h = 1.0 / rate;
  const auto n = static_cast<std::size_t>(std::floor((end() - begin()) * rate + 1e-9)) + 1;
  std::vector<TruthSample> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = begin() + static_cast<double>(i) * h;
    // central differences over one period, one-sided at the ends
    const double t0 = std::max(begin(), t - h), t1 = std::min(end(), t + h);
    const Pose2 p = at(t), p0 = at(t0), p1 = at(t1);
    TruthSample s{t, p, 0.0, 0.0};
    if (t1 > t0) {
      s.v = ((p1.x - p0.x) * std::cos(p.theta) + (p1.y - p0.y) * std::sin(p.theta)) / (t1 - t0);
      s.omega = wrap_angle(p1.theta - p0.theta) / (t1 - t0);
    }
    out.push_back(s);
  }
  return out;
}

namespace {

// the cells a segment crosses, in order, by a grid walk (Amanatides and Woo)
template <typename Visit>
void walk_cells(const OccupancyGrid& g, Eigen::Vector2d a, Eigen::Vector2d b, Visit&& visit) {
  const double cs = g.cell_size();
  const Eigen::Vector2d p = (a - g.origin()) / cs, q = (b - g.origin()) / cs;
  int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
  const int x1 = static_cast<int>(std::floor(q.x())), y1 = static_cast<int>(std::floor(q.y()));
  const Eigen::Vector2d d = q - p;
  const int sx = d.x() > 0 ? 1 : -1, sy = d.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double dx = d.x() != 0.0 ? std::abs(1.0 / d.x()) : inf;
  const double dy = d.y() != 0.0 ? std::abs(1.0 / d.y()) : inf;
  double tx = d.x() != 0.0
                  ? (sx > 0 ? std::floor(p.x()) + 1 - p.x() : p.x() - std::floor(p.x())) * dx
                  : inf;
  double ty = d.y() != 0.0
                  ? (sy > 0 ? std::floor(p.y()) + 1 - p.y() : p.y() - std::floor(p.y())) * dy
                  : inf;
  const int steps = std::abs(x1 - x) + std::abs(y1 - y);
  for (int i = 0; i <= steps; ++i) {
    visit(Cell{x, y});
    if (tx < ty) {
      tx += dx;
      x += sx;
    } else {
      ty += dy;
      y += sy;
    }
  }
}

}  // namespace

ScanMap build_scan_map(const std::vector<RangeScan>& scans, const std::vector<TruthSample>& path,
                       const ScanMapParams& params) {
  // every beam in the map frame: from the laser to its echo, or as far as it clears free space
  // when it saw nothing
  struct Beam {
    Eigen::Vector2d from, to;
    bool echo;
  };
  std::vector<std::vector<Beam>> beams(scans.size());
  Eigen::AlignedBox2d box;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const RangeScan& s = scans[k];
    const Eigen::Vector2d from(s.laser.x, s.laser.y);
    box.extend(from);
    const double limit =
        s.max_range > 0.0 ? std::min(s.max_range, params.max_range) : params.max_range;
    for (std::size_t i = 0; i < s.ranges.size(); ++i) {
      const double r = s.ranges[i];
      if (!(r > 0.02)) {
        beams[k].push_back({from, from, false});  // no reading
        continue;
      }
      const bool echo = r < limit - 0.01;
      const double a = s.laser.theta + s.start_angle + static_cast<double>(i) * s.angle_step;
      const double reach = echo ? r : std::min(limit, params.free_range);
      const Eigen::Vector2d to = from + reach * Eigen::Vector2d(std::cos(a), std::sin(a));
      beams[k].push_back({from, to, echo});
      if (echo) box.extend(to);
    }
  }
  for (const auto& p : path) box.extend(Eigen::Vector2d(p.pose.x, p.pose.y));
  if (box.isEmpty()) throw Error("no scans to build a map from");

  // the grid: what was seen, and a margin
  const double cs = params.resolution;
  const Eigen::Vector2d lo = box.min().array() - params.margin,
                        hi = box.max().array() + params.margin;
  const Eigen::Vector2d origin((std::floor(lo.x() / cs)) * cs, (std::floor(lo.y() / cs)) * cs);
  const int width = static_cast<int>(std::ceil((hi.x() - origin.x()) / cs));
  const int height = static_cast<int>(std::ceil((hi.y() - origin.y()) / cs));
  ScanMap map{OccupancyGrid(origin, cs, width, height),
              std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height, 0)};
  OccupancyGrid& g = map.grid;
  std::vector<std::uint32_t> ends(g.size(), 0), passes(g.size(), 0);

  // each beam clears what it crosses, the echo marks where it ends; echoes of one surface joined
  for (const auto& scan : beams) {
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const Beam& b = scan[i];
      if ((b.to - b.from).squaredNorm() == 0.0) continue;
      const Cell end = g.cell_of(b.to);
      const Eigen::Vector2d stop =
          (b.to - b.from).norm() > params.free_range
              ? Eigen::Vector2d(b.from + params.free_range * (b.to - b.from).normalized())
              : b.to;
      walk_cells(g, b.from, stop, [&](Cell c) {
        if (g.in_bounds(c) && !(b.echo && c.x == end.x && c.y == end.y)) ++passes[g.index(c)];
      });
      if (!b.echo) continue;
      if (g.in_bounds(end)) ++ends[g.index(end)];
      if (i + 1 < scan.size() && scan[i + 1].echo && (scan[i + 1].to - b.to).norm() < params.join) {
        walk_cells(g, b.to, scan[i + 1].to, [&](Cell c) {
          if (g.in_bounds(c) && !(c.x == end.x && c.y == end.y)) ++ends[g.index(c)];
        });
      }
    }
  }
  for (std::size_t i = 0; i < g.size(); ++i) {
    map.seen[i] = ends[i] + passes[i] > 0;
    const double reached = ends[i] + passes[i];
    const Cell c{static_cast<int>(i % width), static_cast<int>(i / width)};
    g.set_occupied(c, ends[i] > 0 && ends[i] >= params.occupied_ratio * reached);
  }

  // the robot was there: its footprint along the path is free
  const int reach = static_cast<int>(std::ceil(params.footprint / cs));
  for (const auto& p : path) {
    const Cell centre = g.cell_of({p.pose.x, p.pose.y});
    for (int dy = -reach; dy <= reach; ++dy) {
      for (int dx = -reach; dx <= reach; ++dx) {
        const Cell c{centre.x + dx, centre.y + dy};
        if (!g.in_bounds(c)) continue;
        if ((g.center_of(c) - Eigen::Vector2d(p.pose.x, p.pose.y)).norm() > params.footprint)
          continue;
        g.set_occupied(c, false);
        map.seen[g.index(c)] = 1;
      }
    }
  }
  return map;
}

GoalOracle::GoalOracle(const std::vector<TruthSample>& truth, const GoalParams& params)
    : truth_(truth), params_(params) {
  assert(!truth.empty());
  odometer_.assign(truth.size(), 0.0);
  for (std::size_t i = 1; i < truth.size(); ++i)
    odometer_[i] = odometer_[i - 1] + std::hypot(truth[i].pose.x - truth[i - 1].pose.x,
                                                 truth[i].pose.y - truth[i - 1].pose.y);
  // stops: runs of samples slower than stop_speed for at least stop_time; the end is one
  for (std::size_t i = 0; i < truth.size();) {
    if (std::abs(truth[i].v) >= params.stop_speed) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < truth.size() && std::abs(truth[j + 1].v) < params.stop_speed) ++j;
    if (truth[j].t - truth[i].t >= params.stop_time || j + 1 == truth.size())
      stops_.emplace_back(i, j);
    i = j + 1;
  }
  if (stops_.empty() || stops_.back().second + 1 != truth.size())
    stops_.emplace_back(truth.size() - 1, truth.size() - 1);
}

std::size_t GoalOracle::sample_at(double t) const {
  const auto at = std::lower_bound(truth_.begin(), truth_.end(), t,
                                   [](const TruthSample& s, double v) { return s.t < v; });
  return std::min<std::size_t>(static_cast<std::size_t>(at - truth_.begin()), truth_.size() - 1);
}

const std::pair<std::size_t, std::size_t>& GoalOracle::stop_after(std::size_t i) const {
  const auto stop =
      std::find_if(stops_.begin(), stops_.end(), [&](const auto& s) { return s.second >= i; });
  assert(stop != stops_.end());  // the end is a stop
  return *stop;
}

Eigen::Vector2d GoalOracle::along(std::size_t i, std::size_t j, double metres) const {
  const double want = odometer_[i] + metres;
  const auto hi = std::lower_bound(odometer_.begin() + static_cast<std::ptrdiff_t>(i),
                                   odometer_.begin() + static_cast<std::ptrdiff_t>(j), want);
  const std::size_t k = static_cast<std::size_t>(hi - odometer_.begin());
  if (k == 0) return {truth_[0].pose.x, truth_[0].pose.y};
  const double span = odometer_[k] - odometer_[k - 1];
  const double f = span > 0.0 ? std::min(1.0, (want - odometer_[k - 1]) / span) : 1.0;
  const Pose2& a = truth_[k - 1].pose;
  const Pose2& b = truth_[k].pose;
  return {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)};
}

Eigen::Vector2d GoalOracle::goal_at(double t) const {
  // the sample at t, and the next stop not over by then
  const std::size_t i = sample_at(t);
  const auto& stop = stop_after(i);
  const auto& place = truth_[stop.first].pose;
  if (stop.first <= i || odometer_[stop.first] - odometer_[i] <= params_.ahead)
    return {place.x, place.y};
  // farther than `ahead` along the path: the path's point `ahead` metres on
  return along(i, stop.first, params_.ahead);
}

std::optional<Eigen::Vector2d> GoalOracle::goal_for(double t) const {
  switch (params_.rule) {
    case GoalRule::none:
      return std::nullopt;
    case GoalRule::stop: {
      const auto& place = truth_[stop_after(sample_at(t)).first].pose;
      return Eigen::Vector2d(place.x, place.y);
    }
    case GoalRule::waypoint:
      break;
  }
  return goal_at(t);
}

std::vector<Eigen::Vector2d> GoalOracle::route_at(double t) const {
  std::vector<Eigen::Vector2d> route;
  const std::size_t i = sample_at(t);
  const auto& stop = stop_after(i);
  if (stop.first <= i || !(params_.plan > 0.0) || !(params_.plan_spacing > 0.0)) return route;
  const double length = std::min(params_.plan, odometer_[stop.first] - odometer_[i]);
  for (double d = params_.plan_spacing; d < length; d += params_.plan_spacing)
    route.push_back(along(i, stop.first, d));
  route.push_back(along(i, stop.first, length));
  return route;
}

void parse_goal_rule(const std::string& text, GoalParams& params) {
  if (text == "stop" || text == "none") {
    params.rule = text == "stop" ? GoalRule::stop : GoalRule::none;
    return;
  }
  const std::string prefix = "waypoint:";
  if (text.rfind(prefix, 0) == 0) {
    const std::string m = text.substr(prefix.size());
    char* end = nullptr;
    const double ahead = std::strtod(m.c_str(), &end);
    if (!m.empty() && end == m.c_str() + m.size() && ahead > 0.0 && ahead <= 1000.0) {
      params.rule = GoalRule::waypoint;
      params.ahead = ahead;
      return;
    }
  }
  throw Error("expected waypoint:M (M in (0, 1000] m), stop or none, got '" + text + "'");
}

std::string goal_rule_name(const GoalParams& params) {
  switch (params.rule) {
    case GoalRule::stop:
      return "stop";
    case GoalRule::none:
      return "none";
    case GoalRule::waypoint:
      break;
  }
  std::ostringstream out;
  out << "waypoint:" << params.ahead;
  return out.str();
}

std::vector<std::vector<SyncMessage>> make_sync_streams(const DenseTrajectory& trajectory,
                                                        const std::vector<TruthSample>& truth,
                                                        const SyncStreamParams& params) {
  const double span = trajectory.end() - trajectory.begin();
  if (!(span >= params.period))
    throw Error("the corrected poses span " + std::to_string(span) +
                " s, less than one packet period (" + std::to_string(params.period) + " s)");
  const GoalOracle goals(truth, params.goals);
  auto given_goal_at = [&](double t) -> std::optional<Eigen::Vector2d> {
    const auto after = std::upper_bound(params.given_goals.begin(), params.given_goals.end(), t,
                                        [](double v, const TimedGoal& g) { return v < g.t; });
    if (after == params.given_goals.begin()) return std::nullopt;
    return (after - 1)->goal;
  };

  // the robot's state at a stamp: velocities by central differences, as its odometry has them,
  // accelerations over the half second before
  constexpr double kVelocityStep = 0.1;      // s
  constexpr double kAccelerationSpan = 0.5;  // s
  auto velocity = [&](double t) {
    const double t0 = std::max(trajectory.begin(), t - kVelocityStep);
    const double t1 = std::min(trajectory.end(), t + kVelocityStep);
    const Pose2 p = trajectory.at(t), p0 = trajectory.at(t0), p1 = trajectory.at(t1);
    if (!(t1 > t0)) return Eigen::Vector2d(0.0, 0.0);
    return Eigen::Vector2d(
        ((p1.x - p0.x) * std::cos(p.theta) + (p1.y - p0.y) * std::sin(p.theta)) / (t1 - t0),
        wrap_angle(p1.theta - p0.theta) / (t1 - t0));
  };

  std::vector<std::vector<SyncMessage>> runs(static_cast<std::size_t>(params.runs));
  for (int k = 0; k < params.runs; ++k) {
    Rng rng(params.seed ^ (0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(k + 1)));
    const double phase = params.period * static_cast<double>(k) / params.runs;
    std::uint64_t seq = 0;
    for (double t = trajectory.begin() + phase; t <= trajectory.end() + 1e-9;
         t = trajectory.begin() + phase + static_cast<double>(++seq) * params.period) {
      if (rng.uniform() < params.loss) continue;
      SyncMessage m;
      m.robot = params.robot;
      m.stamp = t;
      m.seq = seq;
      m.pose = trajectory.at(t);
      const Eigen::Vector2d now = velocity(t);
      const Eigen::Vector2d before = velocity(std::max(trajectory.begin(), t - kAccelerationSpan));
      m.v = now.x();
      m.omega = now.y();
      m.acceleration = {(now.x() - before.x()) / kAccelerationSpan,
                        (now.y() - before.y()) / kAccelerationSpan};
      if (params.goals.rule == GoalRule::none)
        m.goal.reset();
      else if (const auto given = given_goal_at(t))
        m.goal = *given;
      else
        m.goal = goals.goal_for(t);
      m.path = goals.route_at(t);
      runs[static_cast<std::size_t>(k)].push_back(std::move(m));
    }
  }
  return runs;
}

SpeedStats speed_stats(const std::vector<TruthSample>& truth) {
  constexpr double kDriving = 0.05;  // m/s
  SpeedStats s;
  std::vector<double> driving;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (i > 0)
      s.length +=
          std::hypot(truth[i].pose.x - truth[i - 1].pose.x, truth[i].pose.y - truth[i - 1].pose.y);
    if (std::abs(truth[i].v) >= kDriving) driving.push_back(std::abs(truth[i].v));
  }
  if (driving.empty()) return s;
  std::sort(driving.begin(), driving.end());
  auto at = [&](double p) {
    return driving[static_cast<std::size_t>(
        std::floor(p * static_cast<double>(driving.size() - 1)))];
  };
  s.p50 = at(0.5);
  s.p90 = at(0.9);
  s.p99 = at(0.99);
  s.max = driving.back();
  s.driving_fraction = static_cast<double>(driving.size()) / static_cast<double>(truth.size());
  return s;
}

}  // namespace pss
