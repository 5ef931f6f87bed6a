#include "pss/predictor/speed_profile.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <vector>

#include "quantile.hpp"

namespace pss {

namespace {

// m from the sync's goal (infinite without one)
double distance_to_goal(const SyncMessage& m) {
  return m.goal ? std::hypot(m.goal->x() - m.pose.x, m.goal->y() - m.pose.y)
                : std::numeric_limits<double>::infinity();
}

constexpr double kTurningRate = 0.05;  // rad/s: a sync turning this fast tells the turn rate
// speed persistence: the time constants tried (s); the last is the one that stays
constexpr double kPersistenceCandidates[] = {0.5, 1.0,  1.5,  2.0,  3.0,  4.0,  6.0,
                                             8.0, 12.0, 16.0, 24.0, 32.0, 64.0, 1e9};
constexpr double kStays = kPersistenceCandidates[std::size(kPersistenceCandidates) - 1];
static_assert(kStays >= 1e9, "the last persistence candidate is the one that stays");
// the doubt about where a robot that reached its goal has gone since, per metre the speed model
// would have taken it on, until the stream has shown it (as the travel residual's: half)
constexpr double kDefaultBeyondGoal = 0.5;
// and at most this (pairs whose travel beyond the goal was short say little of the ratio)
constexpr double kMostBeyondGoal = 2.0;
// leaving a stop: the hazards tried (ln 1/s: a stop of about 2 h to one of 0.1 s), the turn
// carried on (s) and the fractions of the cruise speed tried
constexpr double kLeastLnHazard = -9.0, kMostLnHazard = 2.0, kLnHazardStep = 0.05;
constexpr double kMostDepartureTurn = 4.0, kDepartureTurnStep = 0.25;
constexpr double kMostDepartureShare = 1.5, kDepartureShareStep = 0.05;

}  // namespace

SpeedProfile::Seen SpeedProfile::seen(const SyncMessage& m) {
  return {m.stamp,
          m.pose.x,
          m.pose.y,
          std::abs(m.v),
          std::abs(m.omega),
          m.pose.theta,
          m.omega,
          distance_to_goal(m),
          m.goal ? m.goal->x() : m.pose.x,
          m.goal ? m.goal->y() : m.pose.y,
          std::nullopt};
}

void SpeedProfile::add(const SyncMessage& m) {
  Seen s = seen(m);
  if (!syncs_.empty()) s.before = before_of(syncs_.back());
  syncs_.push_back(s);
  if (syncs_.size() > history_) syncs_.pop_front();
}

SpeedProfile::Before SpeedProfile::before_of(const Seen& s) {
  return {s.v, s.to_goal, s.x, s.y, s.goal_x, s.goal_y};
}

double SpeedProfile::cruise_speed(const DriveLimits& limits, const PssParams& p) const {
  // the speeds of the syncs that show the robot driving
  std::vector<double> driving;
  for (const Seen& s : syncs_)
    if (s.v >= p.driving_speed) driving.push_back(s.v);
  double cruise = p.default_speed_fraction * limits.v_max;
  if (driving.size() >= p.min_samples)
    cruise = percentile(std::move(driving), p.speed_percentile);
  else if (!driving.empty())
    cruise = *std::max_element(driving.begin(), driving.end());
  return std::max(cruise, p.min_speed_fraction * limits.v_max);
}

double SpeedProfile::turn_rate(const DriveLimits& limits, const PssParams& p) const {
  // the turn rates of the syncs that show the robot moving or turning
  std::vector<double> moving;
  for (const Seen& s : syncs_)
    if (s.v >= p.driving_speed || s.omega >= kTurningRate) moving.push_back(s.omega);
  double rate = limits.omega_max;
  if (moving.size() >= p.min_samples) rate = percentile(std::move(moving), p.turn_percentile);
  return std::max(rate, p.min_turn_fraction * limits.omega_max);
}

double SpeedProfile::top_speed() const {
  double top = 0.0;
  for (const Seen& s : syncs_) top = std::max(top, s.v);
  return top;
}

double SpeedProfile::top_turn_rate() const {
  double top = 0.0;
  for (const Seen& s : syncs_) top = std::max(top, s.omega);
  return top;
}

double SpeedProfile::expected_travel(double v0, double dt, double cruise, double tau) {
  // the integral of cruise + (v0 - cruise) exp(-t / tau) over [0, dt]
  return cruise * dt - (v0 - cruise) * tau * std::expm1(-dt / tau);
}

SpeedProfile::Start SpeedProfile::start_of(const Seen& a, const PssParams& p) {
  const auto held = [&](double v, double to_goal) {
    return v < p.driving_speed && std::isfinite(to_goal) && to_goal > kJitterMost;
  };
  if (a.v >= p.driving_speed) return Start::driving;
  if (!held(a.v, a.to_goal)) return Start::standing;
  const auto& b = a.before;
  const bool since = b && held(b->v, b->to_goal) &&
                     std::hypot(a.x - b->x, a.y - b->y) <= kJitterMost &&
                     std::hypot(a.goal_x - b->goal_x, a.goal_y - b->goal_y) <= kJitterMost;
  return since ? Start::stuck : Start::held_up;
}

SpeedProfile::Start SpeedProfile::start_at(std::size_t i, const PssParams& p) const {
  return start_of(syncs_[i], p);
}

SpeedProfile::Start SpeedProfile::start_of(const SyncMessage& m, const PssParams& p) const {
  // as the profile learned it (the newest sync of that stamp), or, not learned, after the
  // newest sync stamped earlier (the profile's syncs are in the order of their stamps)
  Seen a = seen(m);
  for (auto it = syncs_.rbegin(); it != syncs_.rend(); ++it) {
    if (it->stamp == m.stamp) return start_of(*it, p);
    if (it->stamp < m.stamp) {
      a.before = before_of(*it);
      break;
    }
  }
  return start_of(a, p);
}

double SpeedProfile::held_travel(const Seen& a, double dt, double cruise, double tau) {
  // the rollout stops at the goal
  return std::min(expected_travel(a.v, dt, cruise, tau), a.to_goal);
}

bool SpeedProfile::held(Start start) {
  return start == Start::held_up || start == Start::stuck;
}

bool SpeedProfile::starts_as(std::size_t i, std::optional<Start> start, const PssParams& p) const {
  const Start s = start_at(i, p);
  return start ? s == *start : held(s);
}

bool SpeedProfile::apart(std::size_t i) const {
  const double dt = syncs_[i].stamp - syncs_[i - 1].stamp;
  return dt > 0.0 && dt <= kPairGap;
}

bool SpeedProfile::pair_starts_as(std::size_t i, std::optional<Start> start,
                                  const PssParams& p) const {
  return apart(i) && starts_as(i - 1, start, p);
}

std::optional<SpeedProfile::Start> SpeedProfile::held_kind(Start start, const PssParams& p) const {
  if (!held(start)) return start;
  std::size_t own = 0;
  for (std::size_t i = 1; i < syncs_.size(); ++i) own += pair_starts_as(i, start, p);
  return own >= p.min_samples ? std::optional<Start>(start) : std::nullopt;
}

double SpeedProfile::persistence(std::optional<Start> start, double cruise, double fallback,
                                 const PssParams& p) const {
  // the pairs of consecutive syncs that drive at both ends, or whose first starts as `start`
  // (none: held up or stuck)
  const bool driving = start == Start::driving;
  const auto counts = [&](std::size_t i) {
    if (!driving) return pair_starts_as(i, start, p);
    return apart(i) && syncs_[i - 1].v >= p.driving_speed && syncs_[i].v >= p.driving_speed;
  };
  std::size_t pairs = 0;
  for (std::size_t i = 1; i < syncs_.size(); ++i) pairs += counts(i);
  if (pairs < p.min_samples) return fallback;
  // the candidate that predicts their mean speeds best
  double best = fallback, best_error = std::numeric_limits<double>::infinity();
  for (double tau : kPersistenceCandidates) {
    double error = 0.0;
    for (std::size_t i = 1; i < syncs_.size(); ++i) {
      const Seen& a = syncs_[i - 1];
      const Seen& b = syncs_[i];
      if (!counts(i)) continue;
      const double dt = b.stamp - a.stamp;
      const double expected =
          driving ? expected_travel(a.v, dt, cruise, tau) : held_travel(a, dt, cruise, tau);
      const double r = (std::hypot(b.x - a.x, b.y - a.y) - expected) / dt;
      error += r * r;
    }
    if (error < best_error) {
      best_error = error;
      best = tau;
    }
  }
  return best;
}

double SpeedProfile::speed_persistence(double cruise, double fallback, const PssParams& p) const {
  return persistence(Start::driving, cruise, fallback, p);
}

double SpeedProfile::hold_persistence(double cruise, double fallback, const PssParams& p) const {
  return persistence(std::nullopt, cruise, fallback, p);
}

double SpeedProfile::hold_persistence(Start start, double cruise, double fallback,
                                      const PssParams& p) const {
  const std::optional<Start> kind = held_kind(start, p);
  // stuck, of which the stream has shown too few pairs: what it has shown of this robot held up
  // here is that it stayed through the gap from the sync before; it stays
  if (start == Start::stuck && !kind) return kStays;
  return persistence(kind, cruise, fallback, p);
}

double SpeedProfile::travel_residual(Start start, double cruise, double tau,
                                     const PssParams& p) const {
  // (a held-up or stuck start whose kind the stream has shown too little of: both kinds')
  const std::optional<Start> kind = held_kind(start, p);
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 1; i < syncs_.size(); ++i) {
    if (!pair_starts_as(i, kind, p)) continue;
    const Seen& a = syncs_[i - 1];
    const Seen& b = syncs_[i];
    const double dt = b.stamp - a.stamp;
    // a robot standing at its goal (or without one) is expected to stay
    const double expected = start == Start::standing  ? 0.0
                            : start == Start::driving ? expected_travel(a.v, dt, cruise, tau)
                                                      : held_travel(a, dt, cruise, tau);
    const double r = (std::hypot(b.x - a.x, b.y - a.y) - expected) / dt;
    sum += r * r;
    ++n;
  }
  // until the stream has shown enough: half the cruise speed of doubt; then that as one pair
  // (without it, a stream of standing syncs that all stayed gives a raw spread of 0, and the
  // calibration's factor for a robot that then left one is unbounded)
  const double doubt = 0.25 * cruise * cruise;
  return n >= p.min_samples ? (sum + doubt) / static_cast<double>(n + 1) : doubt;
}

double SpeedProfile::beyond_goal(double cruise, double tau, const PssParams& p) const {
  double beyond = 0.0, expected = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 1; i < syncs_.size(); ++i) {
    const Seen& a = syncs_[i - 1];
    const Seen& b = syncs_[i];
    const double dt = b.stamp - a.stamp;
    if (a.v < p.driving_speed || !std::isfinite(a.to_goal) || !(dt > 0.0) || dt > kPairGap)
      continue;
    // how much farther than its goal the speed model would have taken it
    const double past = expected_travel(a.v, dt, cruise, tau) - a.to_goal;
    if (!(past > 0.0)) continue;
    beyond += (b.x - a.goal_x) * (b.x - a.goal_x) + (b.y - a.goal_y) * (b.y - a.goal_y);
    expected += past * past;
    ++n;
  }
  if (n < std::max<std::size_t>(p.min_samples, 1)) return kDefaultBeyondGoal;
  return std::min(std::sqrt(beyond / expected), kMostBeyondGoal);
}

std::optional<SpeedProfile::Departure> SpeedProfile::departure(double cruise,
                                                               const PssParams& p) const {
  // the pairs whose first sync stands at its goal: time apart, where the second is (from the
  // first), the first's heading and turn rate, whether the robot had left
  struct Pair {
    double dt, dx, dy, theta, turn;
    bool left;
  };
  std::vector<Pair> pairs;
  std::size_t left = 0;
  for (std::size_t i = 1; i < syncs_.size(); ++i) {
    const Seen& a = syncs_[i - 1];
    const Seen& b = syncs_[i];
    const double dt = b.stamp - a.stamp;
    // (standing without a goal: at a stop as much as one standing at its goal)
    const bool at_stop = a.to_goal <= kJitterMost || std::isinf(a.to_goal);
    if (a.v >= p.driving_speed || !at_stop || !(dt > 0.0) || dt > kPairGap) continue;
    const double dx = b.x - a.x, dy = b.y - a.y;
    pairs.push_back({dt, dx, dy, a.theta, a.turn, std::hypot(dx, dy) > kJitterMost});
    left += pairs.back().left;
  }
  if (left < p.min_samples) return std::nullopt;

  // the hazard of leaving: the maximum likelihood of which pairs had left (log-concave in it),
  // over a grid of its logarithm from a stop of hours to one of a fraction of a second
  double hazard = 0.0, best = -std::numeric_limits<double>::infinity();
  for (double ln = kLeastLnHazard; ln <= kMostLnHazard; ln += kLnHazardStep) {
    const double rate = std::exp(ln);
    double likelihood = 0.0;
    for (const Pair& q : pairs)
      likelihood += q.left ? std::log(std::max(-std::expm1(-rate * q.dt), 1e-300)) : -rate * q.dt;
    if (likelihood > best) {
      best = likelihood;
      hazard = rate;
    }
  }
  Departure d;
  d.wait = std::numbers::ln2 / hazard;

  // the turn carried on: the direction the robot left in, best predicted
  double best_error = std::numeric_limits<double>::infinity();
  for (double turn = 0.0; turn <= kMostDepartureTurn + 1e-9; turn += kDepartureTurnStep) {
    double error = 0.0;
    for (const Pair& q : pairs)
      if (q.left)
        error += std::abs(std::remainder(std::atan2(q.dy, q.dx) - q.theta - q.turn * turn,
                                         2.0 * std::numbers::pi));
    if (error < best_error) {
      best_error = error;
      d.turn = turn;
    }
  }

  // the speed along that heading once it leaves (when the stay and the turn are over, as the
  // rollout leaves): the fraction of the cruise speed that predicts the second positions best
  best_error = std::numeric_limits<double>::infinity();
  double share = 0.0;
  for (double f = 0.0; f <= kMostDepartureShare + 1e-9; f += kDepartureShareStep) {
    double error = 0.0;
    for (const Pair& q : pairs) {
      const double heading = q.theta + q.turn * d.turn;
      const double along = f * cruise * std::max(0.0, q.dt - std::max(d.wait, d.turn));
      error += std::hypot(q.dx - along * std::cos(heading), q.dy - along * std::sin(heading));
    }
    if (error < best_error - 1e-12) {  // ties stay with the slower (staying first)
      best_error = error;
      share = f;
    }
  }
  if (share <= 0.0) return std::nullopt;
  d.speed = share * cruise;
  return d;
}

double SpeedProfile::position_jitter(const PssParams& p) const {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 1; i < syncs_.size(); ++i) {
    const Seen& a = syncs_[i - 1];
    const Seen& b = syncs_[i];
    if (a.v >= p.driving_speed || b.v >= p.driving_speed || b.stamp - a.stamp > kPairGap) continue;
    const double d2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
    // a robot that moved off in between is not jitter
    if (d2 > kJitterMost * kJitterMost) continue;
    sum += d2;
    ++n;
  }
  // |a - b|^2 of two independent 2-D errors has the mean 4 sigma^2
  return n >= p.min_samples ? std::sqrt(sum / (4.0 * static_cast<double>(n))) : 0.0;
}

}  // namespace pss
