#include "pss/predictor/pss_predictor.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <vector>

#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

namespace {

// a reproducible seed from what identifies a sync, and the ensemble member
std::uint64_t seed_of(const SyncMessage& m, std::uint64_t member) {
  return std::bit_cast<std::uint64_t>(m.stamp) ^ (m.seq.value_or(0) * 0x9e3779b97f4a7c15ULL) ^
         (member * 0xd1b54a32d192ed03ULL);
}

// the speed persistence assumed until the stream has shown enough (s)
constexpr double kDefaultPersistence = 4.0;
// pairs of syncs farther apart than this say little
constexpr double kPairGap = SpeedProfile::kPairGap;
// beyond what the window looks at, the sensors look this much farther (25 laser and 12 sonar
// range-noise sigmas of the B21)
constexpr double kSensorMargin = 0.25;  // m
// how much less a candidate trusting the goal less must have missed to be chosen: a share, and
// a distance (m) at each pair
constexpr double kLessTrust = 0.95;
constexpr double kTrustSlack = 0.05;
// the look-ahead's pairs kept: those the choice at the newest sync and at each sync the
// calibration replays needs
std::size_t lookahead_pairs_kept(const PssParams& p) {
  return p.lookahead_pairs + p.calibration_pairs + 1;
}

}  // namespace

PssPredictor::PssPredictor(const World& world, const ValueIterationPlanner& planner,
                           PssParams params)
    : RolloutPredictor(world.robot().limits, params.step),
      world_(world),
      planner_(planner),
      params_(params),
      sensors_(world),
      control_(world, planner, params_),
      profile_(params.history),
      calibration_(params_) {
  // the sensors see as far as the window looks: a point it uses is at most its range from the
  // robot's origin, so at most that and a mount's distance from the origin from the sensor
  // (the margin: range noise, which only the ensemble's members have)
  double reach = 0.0;
  for (const auto& l : world.robot().lasers)
    reach = std::max(reach, std::hypot(l.mount.x, l.mount.y));
  for (const auto& s : world.robot().sonars)
    reach = std::max(reach, std::hypot(s.mount.x, s.mount.y));
  sensors_.set_range_limit(control_.point_range() + reach + kSensorMargin);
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
  if (window_syncs_.size() > pairs_window()) window_syncs_.pop_front();
  // (a calibration's replay rolls out with the map of the predictor it replays for)
  if (params_.flow && !replaying_) learn_flow(m);
}

void PssPredictor::learn_flow(const SyncMessage& m) {
  if (!flow_) {
    FlowMapParams p;
    p.history = params_.flow_history;
    flow_ = std::make_unique<FlowMap>(planner_, p);
  }
  flow_->learn(m);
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
  const std::optional<double>& arrived = control_.arrived();
  const double gone_on = arrived ? beyond_ * cruise_ * std::max(0.0, h - *arrived) : 0.0;
  return std::sqrt(0.5 * scatter + 0.5 * params_.residual_scale * residual_ * h * h +
                   0.5 * gone_on * gone_on);
}

std::optional<PssPredictor::CalibrationPair> PssPredictor::calibration_error(
    const SyncMessage& next) {
  const double h = next.stamp - sync_->stamp;
  if (!(h > 0.0) || h > kPairGap) return std::nullopt;
  const PredictedState p = RolloutPredictor::predict(next.stamp);
  // the factor on the raw spread that just puts the error within 2 spreads, the floor added in
  // quadrature (none where the floor covers it)
  const double e = std::hypot(p.pose.x - next.pose.x, p.pose.y - next.pose.y);
  const double f = floor_spread();
  const double raw = std::max(raw_spread(h, scatter_about(next.stamp, p.pose)), 1e-9);
  return CalibrationPair{h, 2.0 * std::sqrt(std::max(0.0, 0.25 * e * e - f * f)) / raw};
}

void PssPredictor::calibrate(const SyncMessage& m) {
  const double covered = calibration_.covered_to();
  if (!(m.stamp > covered)) return;
  const std::size_t most = params_.calibration_pairs;
  std::vector<CalibrationPair> pairs;
  if (rolled_from_newest_ && synced() && sync_->stamp < m.stamp && sync_->stamp >= covered) {
    // the usual case: this rollout is the one from the sync before m
    if (const auto e = calibration_error(m)) pairs.push_back(*e);
  } else {
    // replayed: a rollout of the main predictor's parameters from each sync of the pairs not
    // yet covered, having learned all the syncs before it
    std::vector<const SyncMessage*> syncs;
    for (const SyncMessage& w : window_syncs_) syncs.push_back(&w);
    syncs.push_back(&m);
    std::size_t first = syncs.size() - 1;  // the first sync of the first pair to replay
    while (first > 0 && syncs[first]->stamp > covered && syncs.size() - first <= most) --first;
    PssPredictor replay(world_, planner_, params_);
    replay.replaying_ = true;
    replay.flow_owner_ = this;
    replay.lookahead_source_ = &lookahead_pairs_;  // the look-ahead each sync had
    replay.build_ensemble();
    for (std::size_t i = 0; i + 1 < syncs.size(); ++i) {
      if (i < first) {
        replay.learn(*syncs[i]);
        continue;
      }
      replay.sync(*syncs[i]);
      if (const auto e = replay.calibration_error(*syncs[i + 1])) pairs.push_back(*e);
    }
  }
  calibration_.add(pairs, m.stamp);
}

void PssPredictor::restore_calibration(CalibrationState state) {
  calibration_.restore(std::move(state.pairs), state.to);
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
    for (const Intent& intent : intents()) {
      PssParams p = params_;
      p.ensemble = 0;
      p.lookahead_candidates.clear();
      p.follow_lookahead = intent.lookahead;
      p.trust = intent.trust;
      auto shadow = std::make_unique<PssPredictor>(world_, planner_, p);
      shadow->shadow_ = true;
      shadow->flow_owner_ = this;
      for (std::size_t i = 0; i < first; ++i) shadow->learn(*syncs[i]);
      shadow->sync(*syncs[first]);
      shadows_.push_back(std::move(shadow));
    }
  }
  // each pair: how far each shadow's rollout from its first sync missed the second
  for (std::size_t i = first; i + 1 < syncs.size(); ++i) {
    const SyncMessage& b = *syncs[i + 1];
    const double gap = b.stamp - syncs[i]->stamp;
    if (gap > 0.0 && gap <= kPairGap) {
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

std::vector<PssPredictor::Intent> PssPredictor::intents() const {
  std::vector<Intent> out;
  for (const double lookahead : params_.lookahead_candidates)
    out.push_back({lookahead, GoalTrust::full});
  if (params_.goal_trust && !out.empty()) {
    out.push_back({params_.follow_lookahead, GoalTrust::while_headed});
    out.push_back({params_.follow_lookahead, GoalTrust::none});
  }
  return out;
}

PssPredictor::Intent PssPredictor::choose_intent(double stamp) const {
  const std::vector<Intent> candidates = intents();
  // a shadow's are cleared
  if (candidates.empty()) return {params_.follow_lookahead, params_.trust};
  // the candidate that missed least over the most recent pairs up to `stamp`, each weighted by
  // its time apart (errors grow with it, and the longest gaps are where it counts); ties go to
  // the first (trusting the goal more: a sync without one rolls out alike either way)
  const std::deque<LookaheadPair>& pairs =
      lookahead_source_ != nullptr ? *lookahead_source_ : lookahead_pairs_;
  std::vector<double> missed(candidates.size(), 0.0);
  double weight = 0.0;  // the pairs' time apart, summed
  std::size_t n = 0;
  for (auto it = pairs.rbegin(); it != pairs.rend() && n < params_.lookahead_pairs; ++it) {
    if (it->stamp > stamp || it->misses.size() != candidates.size()) continue;
    for (std::size_t k = 0; k < candidates.size(); ++k) missed[k] += it->gap * it->misses[k];
    weight += it->gap;
    ++n;
  }
  // with fewer than lookahead_min_pairs, the default look-ahead, and the trust in the goal once
  // trust_min_pairs tell it (before: trusted while headed)
  const bool all = n >= std::max(params_.min_samples, params_.lookahead_min_pairs);
  if (!all && (!params_.goal_trust || n < std::max(params_.min_samples, params_.trust_min_pairs)))
    return {params_.follow_lookahead,
            params_.goal_trust ? GoalTrust::while_headed : GoalTrust::full};
  // a candidate trusting the goal less must have missed by a share and a distance less than the
  // best trusting it more (a sync without a goal, or a robot that drives the planner's way, rolls
  // out nearly alike either way: the goal keeps its trust)
  std::optional<Intent> chosen;
  double least_missed = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    if (!all && candidates[k].lookahead != params_.follow_lookahead) continue;
    const bool less = chosen && candidates[k].trust != chosen->trust;
    const double bar = less ? kLessTrust * least_missed - kTrustSlack * weight : least_missed;
    if (!(missed[k] < bar)) continue;
    least_missed = missed[k];
    chosen = candidates[k];
  }
  return *chosen;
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
    member->flow_owner_ = flow_owner_ != nullptr ? flow_owner_ : this;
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
  if (leader_ != nullptr) {
    lookahead_ = leader_->lookahead_ * lookahead_factor_;
    trust_ = leader_->trust_;
  } else {
    const Intent intent = choose_intent(m.stamp);
    lookahead_ = intent.lookahead;
    trust_ = intent.trust;
  }

  // the limits: the data sheet's, widened to what the stream shows the robot doing
  DriveLimits lim = sheet;
  lim.v_max = std::max({sheet.v_max, profile_.top_speed(), std::abs(m.v)});
  lim.omega_max = std::max({sheet.omega_max, profile_.top_turn_rate(), std::abs(m.omega)});
  set_limits(lim);
  cruise_ = std::min(profile_.cruise_speed(sheet, params_), lim.v_max);
  const DwaLimits window{cruise_, std::min(profile_.turn_rate(sheet, params_), lim.omega_max),
                         lim.acc_v, lim.acc_omega};
  speed_time_ = params_.speed_time > 0.0
                    ? params_.speed_time
                    : profile_.speed_persistence(cruise_, kDefaultPersistence, params_);
  jitter_ = profile_.position_jitter(params_);
  beyond_ = profile_.beyond_goal(cruise_, speed_time_, params_);
  // standing away from its goal (held up, or turning towards it): it gets going as the stream
  // has shown robots held up as it is (just held up, or stuck since the sync before) getting
  // going (classified as the profile classifies the syncs it learns from)
  const SpeedProfile::Start start = profile_.start_of(m, params_);
  if (SpeedProfile::held(start) && params_.speed_time <= 0.0)
    speed_time_ = profile_.hold_persistence(start, cruise_, speed_time_, params_);
  residual_ = profile_.travel_residual(start, cruise_, speed_time_, params_);
  control_.begin(m, {lim, window, cruise_, speed_time_, lookahead_, trust_, flow()}, profile_);
}

Acceleration PssPredictor::command(const RobotState& s, std::int64_t k) {
  if (const auto stays = control_.at_stop(s, k)) return *stays;
  sensors_.scan(s.pose, params_.sensor_noise ? &rng_ : nullptr, readings_);
  return control_.decide(s, k, readings_);
}

}  // namespace pss
