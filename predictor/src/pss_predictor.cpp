#include "pss/predictor/pss_predictor.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <vector>

#include "pss/predictor/motion_model.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

namespace {

// the p-quantile of `values` (nearest rank below), which must not be empty
double percentile(std::vector<double> values, double p) {
  const auto k = static_cast<std::size_t>(std::floor(p * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// the smallest of `values` (each with its weight, not all 0) below which, with itself, lies the
// share p of their weight
double weighted_quantile(std::vector<std::pair<double, double>> values, double p) {
  double total = 0.0;
  for (const auto& [value, w] : values) total += w;
  std::sort(values.begin(), values.end());
  double below = 0.0;
  for (const auto& [value, w] : values) {
    below += w;
    if (below >= p * total) return value;
  }
  return values.back().first;
}

// m from the sync's goal (infinite without one)
double distance_to_goal(const SyncMessage& m) {
  return m.goal ? std::hypot(m.goal->x() - m.pose.x, m.goal->y() - m.pose.y)
                : std::numeric_limits<double>::infinity();
}

// a reproducible seed from what identifies a sync, and the ensemble member
std::uint64_t seed_of(const SyncMessage& m, std::uint64_t member) {
  return std::bit_cast<std::uint64_t>(m.stamp) ^ (m.seq.value_or(0) * 0x9e3779b97f4a7c15ULL) ^
         (member * 0xd1b54a32d192ed03ULL);
}

constexpr double kTurningRate = 0.05;  // rad/s: a sync turning this fast tells the turn rate
constexpr double kFarAway = 100.0;     // metres: a target "far along the heading"
// speed persistence: pairs of syncs further apart say little; the time constants tried (s), and
// the one assumed until the stream has shown enough
constexpr double kPersistenceGap = 30.0;
constexpr double kPersistenceCandidates[] = {0.5, 1.0,  1.5,  2.0,  3.0,  4.0,  6.0,
                                             8.0, 12.0, 16.0, 24.0, 32.0, 64.0, 1e9};
constexpr double kDefaultPersistence = 4.0;
constexpr double kStays = kPersistenceCandidates[std::size(kPersistenceCandidates) - 1];
static_assert(kStays >= 1e9, "the last persistence candidate is the one that stays");
// the doubt about where a robot that reached its goal has gone since, per metre the speed model
// would have taken it on, until the stream has shown it (as the travel residual's: half)
constexpr double kDefaultBeyondGoal = 0.5;
// and at most this (pairs whose travel beyond the goal was short say little of the ratio)
constexpr double kMostBeyondGoal = 2.0;
// two positions of a standing robot further apart than this are a move, not jitter
constexpr double kJitterMost = 0.3;   // m
constexpr double kStuckSlack = 1e-9;  // s: decisions counted by their period, not rounded off
constexpr double kMostSlowFrom = 80.0 * std::numbers::pi / 180.0;
// the calibration's factor on the raw spread stays within these (a raw spread near 0, a robot
// whose syncs never differ, would otherwise give any factor)
constexpr double kLeastScale = 1e-2, kMostScale = 1e3;
// leaving a stop: the hazards tried (ln 1/s: a stop of about 2 h to one of 0.1 s), the turn
// carried on (s) and the fractions of the cruise speed tried
constexpr double kLeastLnHazard = -9.0, kMostLnHazard = 2.0, kLnHazardStep = 0.05;
constexpr double kMostDepartureTurn = 4.0, kDepartureTurnStep = 0.25;
constexpr double kMostDepartureShare = 1.5, kDepartureShareStep = 0.05;
// beyond what the window looks at, the sensors look this much farther (25 laser and 12 sonar
// range-noise sigmas of the B21)
constexpr double kSensorMargin = 0.25;  // m
// the look-ahead's pairs kept: those the choice at the newest sync and at each sync the
// calibration replays needs
std::size_t lookahead_pairs_kept(const PssParams& p) {
  return p.lookahead_pairs + p.calibration_pairs + 1;
}
// the goal counts as in sight when the planner's target is this close to it
constexpr double kGoalInSight = 0.1;  // m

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
  return dt > 0.0 && dt <= kPersistenceGap;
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
    if (a.v < p.driving_speed || !std::isfinite(a.to_goal) || !(dt > 0.0) || dt > kPersistenceGap)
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
    if (a.v >= p.driving_speed || !(a.to_goal <= kJitterMost) || !(dt > 0.0) ||
        dt > kPersistenceGap)
      continue;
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
    if (a.v >= p.driving_speed || b.v >= p.driving_speed || b.stamp - a.stamp > kPersistenceGap)
      continue;
    const double d2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
    // a robot that moved off in between is not jitter
    if (d2 > kJitterMost * kJitterMost) continue;
    sum += d2;
    ++n;
  }
  // |a - b|^2 of two independent 2-D errors has the mean 4 sigma^2
  return n >= p.min_samples ? std::sqrt(sum / (4.0 * static_cast<double>(n))) : 0.0;
}

PssPredictor::PssPredictor(const World& world, const ValueIterationPlanner& planner,
                           PssParams params)
    : RolloutPredictor(world.robot().limits, params.step),
      world_(world),
      planner_(planner),
      params_(params),
      steps_per_decision_(std::max<std::int64_t>(1, std::llround(params.dwa.period / params.step))),
      sensors_(world),
      window_(world.robot(), params.dwa),
      profile_(params.history) {
  assert(std::abs(steps_per_decision_ * params.step - params.dwa.period) < 1e-9 &&
         "the odometry step must divide the decision period");
  // the sensors see as far as the window looks: a point it uses is at most its range from the
  // robot's origin, so at most that and a mount's distance from the origin from the sensor
  // (the margin: range noise, which only the ensemble's members have)
  double reach = 0.0;
  for (const auto& l : world.robot().lasers)
    reach = std::max(reach, std::hypot(l.mount.x, l.mount.y));
  for (const auto& s : world.robot().sonars)
    reach = std::max(reach, std::hypot(s.mount.x, s.mount.y));
  sensors_.set_range_limit(window_.point_range() + reach + kSensorMargin);
}

PssPredictor::~PssPredictor() = default;

void PssPredictor::sync(const SyncMessage& m) {
  if (learns_lookahead()) cover_lookahead(m);
  // the calibration runs once the spread has been asked for (the members exist)
  if (!ensemble_.empty() && !replaying_) calibrate(m);
  RolloutPredictor::sync(m);  // learns m, the members too
  for (auto& member : ensemble_) member->resynchronise(m);
  rolled_from_newest_ = true;
}

void PssPredictor::learn(const SyncMessage& m) {
  profile_.add(m);
  for (auto& member : ensemble_) member->learn(m);
  rolled_from_newest_ = false;          // sync() says otherwise
  if (member_ != 0 || shadow_) return;  // the members and shadows are not calibrated
  window_syncs_.push_back(m);
  if (window_syncs_.size() > learning_window()) window_syncs_.pop_front();
}

void PssPredictor::enable_spread(bool on) {
  // once built, the members stay (following every sync) so that asking again costs no rebuild;
  // while the spread is off they are not rolled out
  spread_ = on;
  if (on && ensemble_.empty()) {
    build_ensemble();
    if (synced()) {
      // the pairs up to the newest sync, replayed (the newest is learned already)
      const SyncMessage newest = window_syncs_.back();
      window_syncs_.pop_back();
      calibrate(newest);
      window_syncs_.push_back(newest);
    }
  }
}

double PssPredictor::scatter_about(double t, const Pose2& pose) {
  double scatter = 0.0;
  for (auto& member : ensemble_) {
    const PredictedState q = member->predict(t);
    scatter +=
        (q.pose.x - pose.x) * (q.pose.x - pose.x) + (q.pose.y - pose.y) * (q.pose.y - pose.y);
  }
  return ensemble_.empty() ? 0.0 : scatter / static_cast<double>(ensemble_.size());
}

double PssPredictor::floor_spread() const {
  return std::max(params_.spread_floor, jitter_);
}

double PssPredictor::raw_spread(double h, double scatter) const {
  // per axis: the radial variances halved
  const double gone_on = arrived_ ? beyond_ * cruise_ * std::max(0.0, h - *arrived_) : 0.0;
  return std::sqrt(0.5 * scatter + 0.5 * params_.residual_scale * residual_ * h * h +
                   0.5 * gone_on * gone_on);
}

std::optional<PssPredictor::CalibrationPair> PssPredictor::calibration_error(
    const SyncMessage& next) {
  const double h = next.stamp - sync_->stamp;
  if (!(h > 0.0) || h > kPersistenceGap) return std::nullopt;
  const PredictedState p = RolloutPredictor::predict(next.stamp);
  // the factor on the raw spread that just puts the error within 2 spreads, the floor added in
  // quadrature (none where the floor covers it)
  const double e = std::hypot(p.pose.x - next.pose.x, p.pose.y - next.pose.y);
  const double f = floor_spread();
  const double raw = std::max(raw_spread(h, scatter_about(next.stamp, p.pose)), 1e-9);
  return CalibrationPair{h, 2.0 * std::sqrt(std::max(0.0, 0.25 * e * e - f * f)) / raw};
}

void PssPredictor::calibrate(const SyncMessage& m) {
  if (!(m.stamp > calibrated_to_)) return;
  const std::size_t most = params_.calibration_pairs;
  if (rolled_from_newest_ && synced() && sync_->stamp < m.stamp && sync_->stamp >= calibrated_to_) {
    // the usual case: this rollout is the one from the sync before m
    if (const auto e = calibration_error(m)) calibration_.push_back(*e);
  } else {
    // replayed: a rollout of the main predictor's parameters from each sync of the pairs not
    // yet covered, having learned all the syncs before it
    std::vector<const SyncMessage*> syncs;
    for (const SyncMessage& w : window_syncs_) syncs.push_back(&w);
    syncs.push_back(&m);
    std::size_t first = syncs.size() - 1;  // the first sync of the first pair to replay
    while (first > 0 && syncs[first]->stamp > calibrated_to_ && syncs.size() - first <= most)
      --first;
    PssPredictor replay(world_, planner_, params_);
    replay.replaying_ = true;
    replay.lookahead_source_ = &lookahead_pairs_;  // the look-ahead each sync had
    replay.build_ensemble();
    for (std::size_t i = 0; i + 1 < syncs.size(); ++i) {
      if (i < first) {
        replay.learn(*syncs[i]);
        continue;
      }
      replay.sync(*syncs[i]);
      if (const auto e = replay.calibration_error(*syncs[i + 1])) calibration_.push_back(*e);
    }
  }
  while (calibration_.size() > most) calibration_.pop_front();
  calibrated_to_ = m.stamp;
  update_pooled_scale();
}

void PssPredictor::restore_calibration(CalibrationState state) {
  calibration_ = std::move(state.pairs);
  while (calibration_.size() > params_.calibration_pairs) calibration_.pop_front();
  calibrated_to_ = state.to;
  update_pooled_scale();
  lookahead_pairs_ = std::move(state.lookahead);
  while (lookahead_pairs_.size() > lookahead_pairs_kept(params_)) lookahead_pairs_.pop_front();
  lookahead_to_ = state.lookahead_to;
  shadows_.clear();
}

bool PssPredictor::learns_lookahead() const {
  return member_ == 0 && !replaying_ && !shadow_ && params_.follow &&
         !params_.lookahead_candidates.empty();
}

void PssPredictor::cover_lookahead(const SyncMessage& m) {
  if (!(m.stamp > lookahead_to_)) return;
  // the pairs of the most recent syncs only (so that a predictor rebuilt from the learning
  // window keeps the same)
  const std::size_t most = lookahead_pairs_kept(params_);
  // the learning window's syncs and m; the pairs to roll out: those ending after the newest
  // covered, at most `most` of them, from syncs[first] on
  std::vector<const SyncMessage*> syncs;
  for (const SyncMessage& w : window_syncs_) syncs.push_back(&w);
  syncs.push_back(&m);
  std::size_t first = syncs.size() - 1;
  while (first > 0 && syncs[first]->stamp > lookahead_to_ && syncs.size() - first <= most) --first;
  if (shadows_.empty() || shadows_at_ != syncs[first]->stamp) {
    // shadows synced at syncs[first], having learned the syncs before it
    shadows_.clear();
    for (const double lookahead : params_.lookahead_candidates) {
      PssParams p = params_;
      p.ensemble = 0;
      p.lookahead_candidates.clear();
      p.follow_lookahead = lookahead;
      auto shadow = std::make_unique<PssPredictor>(world_, planner_, p);
      shadow->shadow_ = true;
      for (std::size_t i = 0; i < first; ++i) shadow->learn(*syncs[i]);
      shadow->sync(*syncs[first]);
      shadows_.push_back(std::move(shadow));
    }
  }
  // each pair: how far each shadow's rollout from its first sync missed the second
  for (std::size_t i = first; i + 1 < syncs.size(); ++i) {
    const SyncMessage& b = *syncs[i + 1];
    const double gap = b.stamp - syncs[i]->stamp;
    if (gap > 0.0 && gap <= kPersistenceGap) {
      LookaheadPair pair{b.stamp, gap, {}};
      for (auto& shadow : shadows_) {
        const PredictedState q = shadow->predict(b.stamp);
        pair.misses.push_back(std::hypot(q.pose.x - b.pose.x, q.pose.y - b.pose.y));
      }
      lookahead_pairs_.push_back(std::move(pair));
    }
    for (auto& shadow : shadows_) shadow->sync(b);
  }
  // only the pairs ending with one of the `most` most recent syncs
  const double oldest = syncs[syncs.size() - 1 - std::min(most, syncs.size() - 1)]->stamp;
  while (!lookahead_pairs_.empty() &&
         (lookahead_pairs_.front().stamp <= oldest || lookahead_pairs_.size() > most))
    lookahead_pairs_.pop_front();
  lookahead_to_ = shadows_at_ = m.stamp;
}

double PssPredictor::choose_lookahead(double stamp) const {
  const std::vector<double>& candidates = params_.lookahead_candidates;
  if (candidates.empty()) return params_.follow_lookahead;  // a shadow's are cleared
  // the candidate that missed least over the most recent pairs up to `stamp`, each weighted by
  // its time apart (errors grow with it, and the longest gaps are where it counts)
  const std::deque<LookaheadPair>& pairs =
      lookahead_source_ != nullptr ? *lookahead_source_ : lookahead_pairs_;
  std::vector<double> missed(candidates.size(), 0.0);
  std::size_t n = 0;
  for (auto it = pairs.rbegin(); it != pairs.rend() && n < params_.lookahead_pairs; ++it) {
    if (it->stamp > stamp || it->misses.size() != candidates.size()) continue;
    for (std::size_t k = 0; k < candidates.size(); ++k) missed[k] += it->gap * it->misses[k];
    ++n;
  }
  if (n < std::max(params_.min_samples, params_.lookahead_min_pairs))
    return params_.follow_lookahead;
  return candidates[static_cast<std::size_t>(std::min_element(missed.begin(), missed.end()) -
                                             missed.begin())];
}

double predictive_widening(double n, double p) {
  if (!(p > 0.0 && p < 1.0)) return 1.0;
  n = std::max(n, 1.0);
  const double known = -std::log1p(-p);  // -ln(1 - p)
  return std::sqrt(n * std::expm1(known / n) / known);
}

void PssPredictor::update_pooled_scale() {
  // all pairs alike: the factor that puts the coverage's share of the errors within 2 raw
  // spreads, widened for how few they are and drawn towards 1 (geometrically) while there are
  // fewer than the prior's
  pooled_scale_ = 1.0;
  if (calibration_.empty()) return;
  std::vector<double> errors;
  for (const CalibrationPair& c : calibration_) errors.push_back(c.error);
  const double n = static_cast<double>(errors.size());
  const double k = std::clamp(0.5 * percentile(std::move(errors), params_.calibration_coverage) *
                                  predictive_widening(n, params_.calibration_coverage),
                              kLeastScale, kMostScale);
  pooled_scale_ = std::exp(std::min(1.0, n / params_.calibration_prior) * std::log(k));
}

std::vector<PssPredictor::WeighedPair> PssPredictor::weigh_calibration(double h) const {
  // by how alike their gaps are to h (in ln(gap)); where all are far from h, the nearest count
  const double width = params_.calibration_width;
  const double ln_h = std::log(std::max(h, 1e-3));
  std::vector<WeighedPair> pairs;
  double least = std::numeric_limits<double>::infinity();
  for (const CalibrationPair& c : calibration_) {
    if (!(c.gap > 0.0)) continue;  // (a restored calibration is not checked)
    const double x = std::log(c.gap) - ln_h;
    pairs.push_back({x, std::pow(x / width, 2), c.error});  // the squared distance until all known
    least = std::min(least, pairs.back().w);
  }
  for (WeighedPair& q : pairs) q.w = std::exp(-0.5 * (q.w - least));
  return pairs;
}

double PssPredictor::factor_trend(double h) const {
  return trend_of(weigh_calibration(h));
}

double PssPredictor::trend_of(const std::vector<WeighedPair>& pairs) const {
  // the pairs shorter than h and those longer: of each, the weighted medians of the factor and
  // of ln(gap / h), and its effective number of pairs
  struct Side {
    std::vector<std::pair<double, double>> factors, xs;  // each with its weight
    double weight = 0.0, weight2 = 0.0;
  } shorter, longer;
  for (const WeighedPair& q : pairs) {
    if (q.x == 0.0) continue;
    Side& side = q.x < 0.0 ? shorter : longer;
    side.factors.emplace_back(q.factor, q.w);
    side.xs.emplace_back(q.x, q.w);
    side.weight += q.w;
    side.weight2 += q.w * q.w;
  }
  if (shorter.factors.size() < params_.min_samples || longer.factors.size() < params_.min_samples)
    return 0.0;
  const double distance =
      weighted_quantile(std::move(longer.xs), 0.5) - weighted_quantile(std::move(shorter.xs), 0.5);
  const double a = weighted_quantile(std::move(shorter.factors), 0.5);
  const double b = weighted_quantile(std::move(longer.factors), 0.5);
  // only between two gaps a kernel's width apart or more (not within the jitter of one gap's
  // pairs), and where both sides' typical factor tells one
  if (!(distance >= params_.calibration_width) || !(a > 0.0) || !(b > 0.0)) return 0.0;
  // in full once the side with fewer (effective) pairs has the prior's; and within [-2, 2]: a
  // steeper one, between gaps a kernel's width apart or more, is the scatter of a handful of long
  // pairs (within 1 edmonton's spreads stayed too wide at 16-18 s, unbounded aces' largest grew
  // from 6 m to 17 m)
  const double n = std::min(shorter.weight * shorter.weight / shorter.weight2,
                            longer.weight * longer.weight / longer.weight2);
  return std::clamp(std::min(1.0, n / params_.calibration_prior) * std::log(b / a) / distance, -2.0,
                    2.0);
}

double PssPredictor::spread_scale(double h) const {
  const std::vector<WeighedPair> pairs = weigh_calibration(h);
  if (pairs.empty()) return pooled_scale_;
  // between the gaps of its pairs, each pair's factor carried to h along the trend between the
  // shorter and the longer pairs' typical factors: the quantile of a mix of two gaps' factors is
  // wider than the quantile at a gap between them where the two differ
  const double slope = trend_of(pairs);
  std::vector<std::pair<double, double>> weighted;  // factor, then its weight
  double sum = 0.0, sum2 = 0.0, longest = -std::numeric_limits<double>::infinity();  // ln(gap/h)
  for (const WeighedPair& q : pairs) {
    weighted.emplace_back(q.factor * std::exp(-slope * q.x), q.w);
    sum += q.w;
    sum2 += q.w * q.w;
    longest = std::max(longest, q.x);
  }
  const double q = weighted_quantile(std::move(weighted), params_.calibration_coverage);
  // those pairs' factor, widened for their effective number and, while that is small, drawn
  // towards the pooled one, or the raw spread's 1 where the pooled is narrower (the pooled
  // factor is mostly that of other gaps: a robot's errors grow faster than the raw spread from
  // one gap to the next as often as slower)
  const double n = sum * sum / sum2;
  const double k = std::clamp(0.5 * q * predictive_widening(n, params_.calibration_coverage),
                              kLeastScale, kMostScale);
  const double a = std::min(1.0, n / params_.calibration_prior);
  const double scale =
      std::exp(a * std::log(k) + (1.0 - a) * std::log(std::max(pooled_scale_, 1.0)));
  // longer after a sync than any pair was apart, errors may grow faster than the pairs showed:
  // no narrower than the raw spread there
  if (longest >= 0.0) return scale;
  const double b = std::exp(-0.5 * std::pow(longest / params_.calibration_width, 2));
  return std::exp(b * std::log(scale) + (1.0 - b) * std::log(std::max(scale, 1.0)));
}

void PssPredictor::build_ensemble() {
  // each member: the learned parameters perturbed (seeded by its index), noisy sensors
  for (int k = 1; k <= params_.ensemble; ++k) {
    Rng rng(0x5eed0000ULL + static_cast<std::uint64_t>(k));
    PssParams p = params_;
    p.ensemble = 0;
    p.sensor_noise = true;
    p.steer_time *= std::exp(params_.parameter_sigma * rng.normal());
    p.follow_lookahead *= std::exp(params_.parameter_sigma * rng.normal());
    const double lookahead_factor = p.follow_lookahead / params_.follow_lookahead;
    p.speed_percentile =
        std::clamp(p.speed_percentile + 0.5 * params_.parameter_sigma * rng.normal(), 0.1, 0.9);
    p.dwa.heading_weight *= std::exp(params_.parameter_sigma * rng.normal());
    p.dwa.clearance_weight *= std::exp(params_.parameter_sigma * rng.normal());
    auto member = std::make_unique<PssPredictor>(world_, planner_, p);
    member->member_ = static_cast<std::uint64_t>(k);
    member->leader_ = this;  // its look-ahead: this one's, scaled
    member->lookahead_factor_ = lookahead_factor;
    member->profile_ = profile_;
    if (synced()) member->resynchronise(*sync_);
    ensemble_.push_back(std::move(member));
  }
}

PredictedState PssPredictor::predict(double t) {
  PredictedState s = RolloutPredictor::predict(t);
  if (!spread_) return s;
  // the floor, and the calibrated raw spread: the members' scatter about this prediction and
  // what the route cannot know, how far along it the robot gets
  const double h = std::max(0.0, s.since_sync);
  const double f = floor_spread(), m = spread_scale(h) * raw_spread(h, scatter_about(t, s.pose));
  s.spread = std::sqrt(f * f + m * m);
  return s;
}

void PssPredictor::begin(const SyncMessage& m) {
  const DriveLimits& sheet = world_.robot().limits;
  rng_ = Rng(seed_of(m, member_));
  at_goal_ = false;
  blocked_ = 0;
  lookahead_ =
      leader_ != nullptr ? leader_->lookahead_ * lookahead_factor_ : choose_lookahead(m.stamp);
  value_function_.reset();
  goal_.reset();
  heading_.reset();
  decision_ = {};
  acc_ = {};

  // the limits: the data sheet's, widened to what the stream shows the robot doing
  DriveLimits lim = sheet;
  lim.v_max = std::max({sheet.v_max, profile_.top_speed(), std::abs(m.v)});
  lim.omega_max = std::max({sheet.omega_max, profile_.top_turn_rate(), std::abs(m.omega)});
  set_limits(lim);
  cruise_ = std::min(profile_.cruise_speed(sheet, params_), lim.v_max);
  dwa_limits_ = {cruise_, std::min(profile_.turn_rate(sheet, params_), lim.omega_max), lim.acc_v,
                 lim.acc_omega};
  speed_time_ = params_.speed_time > 0.0
                    ? params_.speed_time
                    : profile_.speed_persistence(cruise_, kDefaultPersistence, params_);
  jitter_ = profile_.position_jitter(params_);
  beyond_ = profile_.beyond_goal(cruise_, speed_time_, params_);
  arrived_.reset();
  drives_to_goal_ = true;
  sync_speed_ = std::clamp(m.v, 0.0, lim.v_max);
  sync_turn_ = std::clamp(m.omega, -lim.omega_max, lim.omega_max);
  // a sync driving or turning faster than the learned limits keeps its own (this leg's)
  if (std::abs(m.v) >= params_.driving_speed)
    dwa_limits_.v_max = std::max(dwa_limits_.v_max, sync_speed_);
  dwa_limits_.omega_max = std::max(dwa_limits_.omega_max, std::abs(sync_turn_));

  // the goal, as the planner reaches it (a goal outside the grid counts as none)
  if (m.goal) {
    try {
      value_function_ = planner_.value_function(*m.goal, Eigen::Vector2d(m.pose.x, m.pose.y));
      const Eigen::Vector2d& snapped = value_function_->goal();
      goal_ = (snapped - *m.goal).norm() <= world_.grid().cell_size() ? *m.goal : snapped;
    } catch (const Error&) {
      value_function_.reset();
    }
  }
  // standing at its goal: it leaves that stop as the stream has shown robots leave them
  departure_.reset();
  departure_from_.reset();
  if (goal_ && std::abs(m.v) < params_.driving_speed &&
      (Eigen::Vector2d(m.pose.x, m.pose.y) - *goal_).norm() <= kJitterMost)
    drives_to_goal_ = false;
  if (params_.depart && !drives_to_goal_) {
    departure_ = profile_.departure(cruise_, params_);
    if (departure_) departure_heading_ = m.pose.theta + m.omega * departure_->turn;
  }
  // standing away from its goal (held up, or turning towards it): it gets going as the stream
  // has shown robots held up as it is (just held up, or stuck since the sync before) getting
  // going (classified as the profile classifies the syncs it learns from)
  const SpeedProfile::Start start = profile_.start_of(m, params_);
  if (SpeedProfile::held(start) && params_.speed_time <= 0.0)
    speed_time_ = profile_.hold_persistence(start, cruise_, speed_time_, params_);
  residual_ = profile_.travel_residual(start, cruise_, speed_time_, params_);
  // no goal: keep the sync's heading at the sync's speed
  if (!goal_) {
    heading_ = Eigen::Vector2d(std::cos(m.pose.theta), std::sin(m.pose.theta));
    dwa_limits_.v_max = sync_speed_;
  }
  target_ = next_target({m.pose.x, m.pose.y}, on_path_);
}

std::optional<Eigen::Vector2d> PssPredictor::next_target(const Eigen::Vector2d& p,
                                                         bool& on_path) const {
  on_path = false;
  if (value_function_) {
    const auto lookahead = params_.follow ? std::optional<double>(lookahead_) : std::nullopt;
    if (auto t = planner_.target(*value_function_, p, lookahead)) {
      on_path = true;
      return t;
    }
    return goal_;  // no path from here: head for the goal, the window keeps it clear
  }
  if (heading_ && departure_from_) {
    // leaving a stop: the ray from it along the heading it leaves in, pursued
    const double along = std::max(0.0, (p - *departure_from_).dot(*heading_));
    return *departure_from_ + (along + lookahead_) * *heading_;
  }
  if (heading_) return p + kFarAway * *heading_;
  return std::nullopt;
}

double PssPredictor::turn_slowing(double bearing_error) const {
  // slow_from within [0, 80 degrees]: beyond 90 its cosine would turn the speed negative
  const double from = std::clamp(params_.slow_from, 0.0, kMostSlowFrom);
  return std::min(1.0, std::max(0.0, std::cos(bearing_error)) / std::cos(from));
}

std::pair<double, double> PssPredictor::desired(const RobotState& s, std::int64_t k) const {
  const double t = static_cast<double>(k) * params_.step;
  const DriveLimits& lim = limits();
  const Eigen::Vector2d p(s.pose.x, s.pose.y);

  // speed: the sync's, relaxing to the cruise speed (without a goal: the sync's); the goal in
  // sight: no faster than stopping at it allows
  double v =
      heading_ ? sync_speed_ : cruise_ + (sync_speed_ - cruise_) * std::exp(-t / speed_time_);
  if (goal_ && target_ && (*target_ - *goal_).norm() < kGoalInSight) {
    const double to_stop = std::max(0.0, (p - *goal_).norm() - 0.5 * params_.goal_tolerance);
    v = std::min(v, std::sqrt(2.0 * lim.acc_v * to_stop));
  }

  // steering: the sync's turn rate fading into the arc through the pursued point (turning on
  // the spot towards a point behind), slower into turns
  double omega_path = 0.0, slow = 1.0;
  if (target_) {
    const Eigen::Vector2d rf = to_robot_frame(s.pose, *target_);
    const double d = rf.norm(), alpha = std::atan2(rf.y(), rf.x());
    if (d > 1e-6) {
      const double turn = dwa_limits_.omega_max;
      omega_path = std::abs(alpha) > 0.5 * std::numbers::pi
                       ? std::copysign(turn, alpha)
                       : std::clamp(std::max(v, params_.driving_speed) * 2.0 * std::sin(alpha) / d,
                                    -turn, turn);
      if (params_.slow_in_turns) slow = turn_slowing(alpha);
    }
  }
  const double w = std::exp(-t / params_.steer_time);
  return {std::min(v * (w + (1.0 - w) * slow), lim.v_max), w * sync_turn_ + (1.0 - w) * omega_path};
}

Acceleration PssPredictor::command(const RobotState& s, std::int64_t k) {
  // between decisions the commanded accelerations hold
  if (k % steps_per_decision_ != 0) return acc_;
  const double period = params_.dwa.period;
  const DriveLimits& lim = limits();
  const Eigen::Vector2d p(s.pose.x, s.pose.y);

  // at the goal it stops and stays, or, at a stop when synced, leaves it when robots leave them:
  // along the heading it turns to, as without a goal
  const double t = static_cast<double>(k) * params_.step;
  if (goal_ && !at_goal_ && (p - *goal_).norm() <= params_.goal_tolerance) {
    at_goal_ = true;
    // driven to (a sync standing at its goal leaves it, or not, as the stream has shown)
    if (drives_to_goal_) arrived_ = t;
  }
  if (at_goal_ && departure_ && t >= std::max(departure_->wait, departure_->turn)) {
    heading_ = Eigen::Vector2d(std::cos(departure_heading_), std::sin(departure_heading_));
    departure_from_ = p;
    sync_speed_ = dwa_limits_.v_max = departure_->speed;
    goal_.reset();
    value_function_.reset();
    departure_.reset();
    at_goal_ = false;
  }
  if (at_goal_) {
    // (a robot about to leave turns on as the sync showed it turning, for the time learned)
    const double turn = departure_ && t < departure_->turn ? sync_turn_ : 0.0;
    decision_ = {};
    acc_ = {std::clamp(-s.v / period, -lim.acc_v, lim.acc_v),
            std::clamp((turn - s.omega) / period, -lim.acc_omega, lim.acc_omega)};
    return acc_;
  }

  // sense and re-take the planner's target
  sensors_.scan(s.pose, params_.sensor_noise ? &rng_ : nullptr, readings_);
  window_.set_obstacles(readings_);
  target_ = next_target(p, on_path_);

  // the robot's own motion bent towards the plan, within a period's accelerations, when the
  // dynamic window admits it
  bool may_unstick = false;
  if (params_.follow) {
    auto [v, omega] = desired(s, k);
    v = std::max(0.0, std::clamp(v, s.v - lim.acc_v * period, s.v + lim.acc_v * period));
    omega = std::clamp(omega, s.omega - lim.acc_omega * period, s.omega + lim.acc_omega * period);
    // (only towards a point of the planner's path: in line of sight of the robot, clear of the
    // map's obstacles grown by its radius)
    may_unstick = v > 0.0 && on_path_ && params_.unstick_time > 0.0;
    const bool free = window_.admissible(v, omega, lim.acc_v);
    if (free) blocked_ = 0;
    // the window has not let the robot drive (it braked, stood or turned on the spot) for
    // unstick_time while the plan's command drives on: that command (the real robot got through)
    const bool stuck = static_cast<double>(blocked_) * period >= params_.unstick_time - kStuckSlack;
    if (free || (may_unstick && stuck)) {
      decision_ = {};
      decision_.v = v;
      decision_.omega = omega;
      decision_.outcome = v > 0.0 ? DwaDecision::Outcome::drive : DwaDecision::Outcome::rotate;
      acc_ = {(v - s.v) / period, (omega - s.omega) / period};
      return acc_;
    }
  }

  // otherwise the dynamic window's choice among the admissible velocities
  DwaLimits window_limits = dwa_limits_;
  if (goal_ && target_ && (*target_ - *goal_).norm() < 0.5 * params_.goal_tolerance) {
    // the goal in sight: no faster than stopping at it allows
    window_limits.v_max =
        std::min(window_limits.v_max, std::sqrt(2.0 * lim.acc_v * (p - *goal_).norm()));
  }
  std::optional<Eigen::Vector2d> target_rf;
  if (target_) target_rf = to_robot_frame(s.pose, *target_);
  if (target_rf && params_.slow_in_turns) {
    const double error = std::atan2(target_rf->y(), target_rf->x());
    window_limits.v_max *= turn_slowing(error);
  }
  decision_ = window_.decide(s.v, s.omega, target_rf, window_limits);
  blocked_ = may_unstick && decision_.v <= 0.0 ? blocked_ + 1 : 0;
  acc_ = {(decision_.v - s.v) / period, (decision_.omega - s.omega) / period};
  return acc_;
}

}  // namespace pss
