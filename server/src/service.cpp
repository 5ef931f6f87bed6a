// Robot sessions, sync validation and eviction (see service.hpp).
#include "pss/server/service.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <iostream>
#include <nlohmann/json.hpp>

#include "format.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/pss_predictor.hpp"
#include "pss/predictor/world.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/sync_bus.hpp"

namespace pss {

namespace {

using SteadyClock = std::chrono::steady_clock;

// publishes of one sync that may find another replica's newer one in the stream first
constexpr int kPublishAttempts = 8;

// compares without leaking where the first difference is
bool same_token(std::string_view a, std::string_view b) {
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (std::size_t i = 0; i < a.size(); ++i)
    diff |= static_cast<unsigned>(a[i] ^ (i < b.size() ? b[i] : 0));
  return diff == 0;
}

void check_limit(double value, double limit, const char* field) {
  if (std::abs(value) > limit)
    throw ServiceError(
        400, std::string(field) + ": |" + format_exact(value) + "| exceeds " + format_exact(limit));
}

ServiceError bad_id(std::string_view what, std::string_view id) {
  return ServiceError(400, std::string(what) + "'" + std::string(id.substr(0, 80)) +
                               "' does not match [A-Za-z0-9_-]{1,64}");
}

void push_bounded(std::deque<SyncMessage>& q, const SyncMessage& m, std::size_t limit) {
  q.push_back(m);
  while (q.size() > limit) q.pop_front();
}

// takes the syncs into a predictor as if it had sync()ed each: learn() all but the newest,
// then sync() the newest (the only one that plans)
void feed(Predictor& p, const std::vector<SyncMessage>& syncs) {
  if (syncs.empty()) return;
  for (std::size_t i = 0; i + 1 < syncs.size(); ++i) p.learn(syncs[i]);
  p.sync(syncs.back());
}

}  // namespace

struct Service::Session {
  explicit Session(std::string i) : id(std::move(i)) {}
  const std::string id;

  // the state lock: held for short sections only
  std::mutex mutex;
  std::optional<SyncMessage> newest;
  std::deque<SyncMessage> recent;   // the newest accepted syncs, at most the learning window
  bool recent_loaded = true;        // false: evicted; `recent` holds only syncs since then
  std::deque<SyncMessage> history;  // without a data dir: the most recent accepted syncs
  std::uint64_t accepted = 0, older = 0, duplicate = 0;
  SteadyClock::time_point last_used = SteadyClock::now();
  bool removed = false;    // forgotten (no data dir): a sync must find or make another session
  bool announced = false;  // the robot listener was told it appeared (and not evicted since)
  std::uint64_t seq = 0;   // with a bus: the stream sequence of `newest` (0: none)

  // with a bus: this replica publishes the robot's syncs one at a time (taken before the state
  // lock, never held by deliveries)
  std::mutex publish_mutex;

  // the predictor lock: held while they roll out
  std::mutex predictor_mutex;
  std::unique_ptr<Predictor> pss, extrapolation;
  std::uint64_t pss_seen = 0, extrapolation_seen = 0;  // the `accepted` count each has taken
  // what an evicted PSS predictor's spread had learned, for the one rebuilt after it
  std::optional<PssPredictor::CalibrationState> pss_calibration;

  // drops the PSS predictor, keeping what it learned beyond the syncs
  void evict_pss() {
    if (const auto* p = dynamic_cast<const PssPredictor*>(pss.get()))
      pss_calibration = p->calibration_state();
    pss.reset();
  }

  void apply(const SyncMessage& m, std::size_t window, std::size_t memory_history) {
    newest = m;
    ++accepted;
    push_bounded(recent, m, window);
    if (memory_history > 0) push_bounded(history, m, memory_history);
  }

  // whether the listener is to be told that the robot appeared (once until it is evicted)
  bool announce() {
    if (announced || !newest) return false;
    announced = true;
    return true;
  }

  // whether `m` is no newer than the newest: then it is counted and `result` says so
  bool stale(const SyncMessage& m, SyncResult& result) {
    if (!newest || m.stamp > newest->stamp) return false;
    const bool is_duplicate = m.stamp == newest->stamp;
    ++(is_duplicate ? duplicate : older);
    result.reason = is_duplicate ? "duplicate" : "older";
    result.newest_stamp = newest->stamp;
    return true;
  }

  // a message of the stream, in stream order: applied when it is newer than `newest`; false
  // when it was seen already (this replica's own, delivered back) or is older
  bool take(const StoredSync& stored, std::size_t window) {
    if (stored.seq <= seq) return false;
    seq = stored.seq;
    if (newest && stored.message.stamp <= newest->stamp) return false;
    apply(stored.message, window, 0);
    return true;
  }
};

Service::Service(const World& world, const ValueIterationPlanner& planner, ServiceOptions options,
                 Metrics& metrics)
    : world_(world), planner_(planner), options_(std::move(options)), metrics_(metrics) {
  if (!options_.clock) {
    options_.clock = [] {
      return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
          .count();
    };
  }
  window_ = std::max<std::size_t>(1, make_predictor("pss", world_, planner_)->learning_window());
  if (options_.bus) {
    if (!options_.data_dir.empty())
      throw Error("--data-dir: not used with --nats (the stream is the store)");
    options_.memory_history = 0;  // the stream answers syncs?from=&to=
    // every robot's newest sync before the first request; no delivery outlives a failed start
    try {
      options_.bus->start([this](const StoredSync& stored) { receive(stored); });
    } catch (...) {
      options_.bus->stop();
      throw;
    }
  } else if (!options_.data_dir.empty()) {
    options_.memory_history = 0;  // the log on disk answers syncs?from=&to=
    store_ = std::make_unique<SyncStore>(options_.data_dir / "robots", options_.log_max_bytes);
    reload();
  }
  metrics_.set_gauge("pss_robots", "Robots the service knows.",
                     [this] { return static_cast<double>(robot_ids().size()); });
  metrics_.set_gauge("pss_robots_in_memory", "Robots whose syncs and predictors are in memory.",
                     [this] { return static_cast<double>(robots_in_memory()); });
  if (options_.idle_evict > 0.0) evict_thread_ = std::thread([this] { run_evictions(); });
}

Service::~Service() {
  if (options_.bus) options_.bus->stop();
  {
    const std::lock_guard lock(evict_mutex_);
    stopping_ = true;
  }
  evict_wake_.notify_all();
  if (evict_thread_.joinable()) evict_thread_.join();
  metrics_.set_gauge("pss_robots", "", nullptr);
  metrics_.set_gauge("pss_robots_in_memory", "", nullptr);
  if (store_) store_->flush();
}

double Service::now() const {
  return options_.clock() + options_.clock_offset;
}

void Service::reload() {
  // each robot's newest sync (a future stamp there would freeze it: such lines are passed over)
  const double max_stamp = now() + options_.max_future;
  for (const auto& id : store_->robots()) {
    auto newest = store_->tail(id, 1, max_stamp);
    if (newest.empty()) continue;
    auto session = std::make_shared<Session>(id);
    session->newest = std::move(newest.back());
    session->newest->robot = id;
    session->recent_loaded = false;
    session->announced = true;  // robot_ids() lists it for a listener set later
    sessions_.emplace(id, std::move(session));
  }
}

void Service::receive(const StoredSync& stored) {
  try {
    const SessionPtr s = session_for_sync(stored.message.robot);
    bool appeared = false;
    {
      const std::lock_guard lock(s->mutex);
      if (s->take(stored, window_)) {
        s->last_used = SteadyClock::now();
        appeared = s->announce();
        metrics_.add_counter(
            "pss_stream_syncs_applied_total",
            "Syncs applied as the stream delivered them (other replicas' mostly).");
      }
    }
    if (appeared) notify(s->id, RobotEvent::appeared);
  } catch (const ServiceError&) {
    // one robot more than --max-robots: this replica does not answer for it
    metrics_.add_counter("pss_stream_syncs_dropped_total",
                         "Syncs of the stream passed over (more robots than --max-robots).");
  }
}

void Service::load_recent(Session& s) {
  // read outside the state lock (syncs go on meanwhile), then merged with those since
  std::vector<SyncMessage> tail;
  bool loaded = true;
  if (store_) tail = store_->tail(s.id, window_, now() + options_.max_future);
  if (options_.bus) {
    try {
      tail = options_.bus->tail(s.id, window_, now() + options_.max_future);
      s.pss.reset();  // one made from memory alone meanwhile learnt from fewer syncs
    } catch (const ServiceError&) {
      loaded = false;  // the stream unreachable: predicted from memory until it is back
    }
  }
  const std::lock_guard lock(s.mutex);
  if (s.recent_loaded) return;
  std::deque<SyncMessage> merged;
  for (auto& m : tail) {
    m.robot = s.id;
    merged.push_back(std::move(m));
  }
  for (const auto& m : s.recent)
    if (merged.empty() || m.stamp > merged.back().stamp) merged.push_back(m);
  // the newest is always there (a log that lost it, or none at all)
  if (s.newest && (merged.empty() || merged.back().stamp < s.newest->stamp))
    merged.push_back(*s.newest);
  while (merged.size() > window_) merged.pop_front();
  s.recent = std::move(merged);
  s.recent_loaded = loaded;
}

SyncMessage Service::validate(std::string_view body) const {
  SyncMessage m;
  try {
    m = parse_sync(body);
  } catch (const std::exception& e) {
    throw ServiceError(400, e.what());
  }
  // the world's bounds: a pose or goal outside them is no localisation anyone should believe
  const auto area = world_.area();
  const auto inside = [&](double x, double y) {
    return x >= area.min().x() && x <= area.max().x() && y >= area.min().y() && y <= area.max().y();
  };
  if (!inside(m.pose.x, m.pose.y))
    throw ServiceError(400, "pose: (" + format_exact(m.pose.x) + ", " + format_exact(m.pose.y) +
                                ") lies outside the world [" + format_exact(area.min().x()) + ", " +
                                format_exact(area.max().x()) + "] x [" +
                                format_exact(area.min().y()) + ", " + format_exact(area.max().y()) +
                                "]");
  if (m.goal && !inside(m.goal->x(), m.goal->y()))
    throw ServiceError(400, "goal: (" + format_exact(m.goal->x()) + ", " +
                                format_exact(m.goal->y()) + ") lies outside the world");
  // the robot's limits, with room for odometry noise and sloppy senders
  const DriveLimits& l = world_.robot().limits;
  const double k = options_.limit_factor;
  check_limit(m.v, k * std::max(l.v_max, std::abs(l.v_min)), "velocity.v");
  check_limit(m.omega, k * l.omega_max, "velocity.omega");
  check_limit(m.acceleration.v, k * l.acc_v, "acceleration.v");
  check_limit(m.acceleration.omega, k * l.acc_omega, "acceleration.omega");
  return m;
}

Service::SessionPtr Service::find(std::string_view robot) const {
  if (!valid_robot_id(robot)) throw bad_id("robot id ", robot);
  const std::shared_lock lock(sessions_mutex_);
  const auto it = sessions_.find(robot);
  return it == sessions_.end() ? nullptr : it->second;
}

Service::SessionPtr Service::session_for_sync(const std::string& id) {
  if (SessionPtr s = find(id)) return s;
  const std::unique_lock lock(sessions_mutex_);
  if (const auto it = sessions_.find(id); it != sessions_.end()) return it->second;
  if (sessions_.size() >= options_.max_robots)
    throw ServiceError(503, "too many robots (" + std::to_string(options_.max_robots) + ")");
  auto session = std::make_shared<Session>(id);
  // with a bus the robot may have older syncs in the stream: read on the first prediction
  if (options_.bus) session->recent_loaded = false;
  return sessions_.emplace(id, std::move(session)).first->second;
}

SyncResult Service::submit_sync(std::string_view robot, std::string_view body,
                                std::optional<std::string_view> token, std::string_view transport) {
  try {
    // who sends, and what
    if (!robot.empty() && !valid_robot_id(robot)) throw bad_id("robot id ", robot);
    if (options_.sync_token && (!token || !same_token(*token, *options_.sync_token)))
      throw ServiceError(401, token ? "wrong sync token" : "this server needs a sync token");
    SyncMessage m = validate(body);
    if (robot.empty()) {
      if (m.robot.empty()) throw ServiceError(400, "robot: the message names no robot");
    } else if (!m.robot.empty() && m.robot != robot) {
      throw ServiceError(400, "robot: the message names '" + m.robot.substr(0, 80) +
                                  "' but was sent for '" + std::string(robot) + "'");
    } else {
      m.robot = std::string(robot);
    }
    // one bad clock must not freeze the robot
    const double clock = now();
    if (m.stamp > clock + options_.max_future)
      throw ServiceError(400, "stamp: " + format_exact(m.stamp) + " lies more than " +
                                  format_exact(options_.max_future) +
                                  " s ahead of the server's clock (" + format_exact(clock) + ")");

    // the newest wins; an accepted one is logged (or stored in the stream) before the reply
    if (options_.bus) return publish(session_for_sync(m.robot), m, transport);
    for (;;) {
      const SessionPtr s = session_for_sync(m.robot);
      SyncResult result;
      result.message = m;
      bool appeared = false;
      {
        const std::lock_guard lock(s->mutex);
        if (s->removed) continue;  // forgotten meanwhile: a new session takes it
        s->last_used = SteadyClock::now();
        if (s->stale(m, result)) {
          metrics_.count_sync(transport, SyncOutcome::stale);
          return result;
        }
        if (store_) store_->append(s->id, to_json(m).dump());
        s->apply(m, window_, options_.memory_history);
        appeared = s->announce();
      }
      if (appeared) notify(s->id, RobotEvent::appeared);
      result.accepted = true;
      result.reason = "accepted";
      result.newest_stamp = m.stamp;
      metrics_.count_sync(transport, SyncOutcome::accepted);
      return result;
    }
  } catch (const ServiceError& e) {
    if (e.status() != 503) metrics_.count_sync(transport, SyncOutcome::refused);
    throw;
  }
}

SyncResult Service::publish(const SessionPtr& s, const SyncMessage& m, std::string_view transport) {
  // no state lock across the round trip: viewers and deliveries go on meanwhile
  const std::lock_guard publishing(s->publish_mutex);
  for (int attempt = 0; attempt < kPublishAttempts; ++attempt) {
    SyncResult result;
    result.message = m;
    std::uint64_t expected = 0;
    {
      const std::lock_guard lock(s->mutex);
      s->last_used = SteadyClock::now();
      if (s->stale(m, result)) {
        metrics_.count_sync(transport, SyncOutcome::stale);
        return result;
      }
      expected = s->seq;
    }
    // stored when the stream's newest of the robot is the one this replica has; else that one is
    // taken and the message compared with it again
    const Published p = options_.bus->publish(s->id, to_json(m).dump(), expected);
    bool appeared = false;
    {
      const std::lock_guard lock(s->mutex);
      s->take(p.newest, window_);
      appeared = s->announce();
      result.newest_stamp = s->newest ? s->newest->stamp : m.stamp;
    }
    if (appeared) notify(s->id, RobotEvent::appeared);
    if (p.stored) {
      result.accepted = true;
      result.reason = "accepted";
      metrics_.count_sync(transport, SyncOutcome::accepted);
      return result;
    }
  }
  throw ServiceError(503, "robot '" + s->id + "': other replicas kept storing newer syncs");
}

Prediction Service::predict(std::string_view robot, std::optional<double> t, bool want_pss,
                            bool want_extrapolation, double quantum, bool want_spread) {
  const SessionPtr s = find(robot);
  if (s == nullptr) throw ServiceError(404, "no robot '" + std::string(robot) + "'");
  // viewers of this robot wait for each other here, syncs never do
  std::unique_lock predictor_lock(s->predictor_mutex);
  if (want_pss && !s->recent_loaded) load_recent(*s);

  // what the predictors have not seen yet, copied out under the state lock
  Prediction p;
  std::vector<SyncMessage> pss_feed, extrapolation_feed;
  bool rebuild_pss = false;
  {
    const std::lock_guard lock(s->mutex);
    if (!s->newest) throw ServiceError(404, "no sync from robot '" + std::string(robot) + "' yet");
    s->last_used = SteadyClock::now();
    p.robot = s->id;
    p.sync = *s->newest;
    p.generation = s->accepted;
    if (want_pss) {
      // caught up from the unseen syncs while they are all in the window, else rebuilt from it
      const std::uint64_t unseen = s->accepted - s->pss_seen;
      rebuild_pss = !s->pss || unseen > s->recent.size();
      const std::size_t n = rebuild_pss ? s->recent.size() : static_cast<std::size_t>(unseen);
      pss_feed.assign(s->recent.end() - static_cast<std::ptrdiff_t>(n), s->recent.end());
    }
    if (want_extrapolation && (!s->extrapolation || s->extrapolation_seen != s->accepted))
      extrapolation_feed.push_back(*s->newest);  // it needs only the newest
  }

  // the time asked for, within the horizon of the newest sync
  const double stamp = p.sync.stamp, horizon = options_.max_horizon;
  if (t) {
    if (!std::isfinite(*t)) throw ServiceError(400, "t: expected a finite number");
    if (!(std::abs(*t - stamp) <= horizon))
      throw ServiceError(400, "t: " + format_exact(*t) + " lies more than " +
                                  format_exact(horizon) + " s from the newest sync (stamp " +
                                  format_exact(stamp) + ")");
    p.requested_t = p.t = *t;
  } else {
    p.requested_t = now();
    p.t = p.requested_t;
    if (p.t - stamp > horizon) p.t = stamp + horizon, p.clamped = true;
    if (stamp - p.t > horizon) p.t = stamp - horizon, p.clamped = true;
  }
  if (quantum > 0.0) p.t = stamp + std::round((p.t - stamp) / quantum) * quantum;

  // catch up and roll out, under the predictor lock only
  if (want_pss) {
    if (rebuild_pss) {
      s->pss = make_predictor("pss", world_, planner_);
      if (auto* rebuilt = dynamic_cast<PssPredictor*>(s->pss.get()); rebuilt && s->pss_calibration)
        rebuilt->restore_calibration(std::move(*s->pss_calibration));
      s->pss_calibration.reset();
    }
    s->pss->enable_spread(want_spread);
    feed(*s->pss, pss_feed);
    s->pss_seen = p.generation;
    p.pss = s->pss->predict(p.t);
  }
  if (want_extrapolation) {
    if (!s->extrapolation) s->extrapolation = make_predictor("extrapolation", world_, planner_);
    feed(*s->extrapolation, extrapolation_feed);
    s->extrapolation_seen = p.generation;
    p.extrapolation = s->extrapolation->predict(p.t);
  }
  predictor_lock.unlock();
  if (want_pss) keep_live(s);
  return p;
}

void Service::keep_live(const SessionPtr& s) {
  std::vector<SessionPtr> evicted;
  {
    const std::lock_guard lock(live_mutex_);
    live_.put(s->id, s, 1);
    while (live_.size() > options_.live_predictors) {
      if (auto last = live_.pop_oldest()->value.lock()) evicted.push_back(std::move(last));
    }
  }
  // outside live_mutex_; a robot whose viewer is rolling out right now keeps its predictor (it
  // is in use) until it is evicted again or goes idle
  for (const SessionPtr& e : evicted) {
    const std::unique_lock lock(e->predictor_mutex, std::try_to_lock);
    if (lock.owns_lock()) e->evict_pss();
  }
}

std::size_t Service::evict_idle() {
  const auto idle = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(options_.idle_evict));
  std::vector<SessionPtr> all;
  {
    const std::shared_lock lock(sessions_mutex_);
    for (const auto& [id, s] : sessions_) all.push_back(s);
  }
  std::size_t evicted = 0;
  std::vector<std::string> forget, went;
  for (const SessionPtr& s : all) {
    // a robot in use is not idle; its predictors, recent syncs and history go
    const std::unique_lock predictor_lock(s->predictor_mutex, std::try_to_lock);
    if (!predictor_lock.owns_lock()) continue;
    const std::lock_guard lock(s->mutex);
    const bool holds =
        s->pss || s->extrapolation || s->recent_loaded || !s->recent.empty() || !s->history.empty();
    if (!holds || SteadyClock::now() - s->last_used < idle) continue;
    s->pss.reset();
    s->pss_calibration.reset();
    s->extrapolation.reset();
    std::deque<SyncMessage>().swap(s->recent);
    std::deque<SyncMessage>().swap(s->history);
    s->recent_loaded = false;
    if (s->announced) went.push_back(s->id);
    s->announced = false;
    ++evicted;
    if (!store_ && !options_.bus) forget.push_back(s->id);  // nothing to come back from
  }
  // without a data directory an idle robot is forgotten
  if (!forget.empty()) {
    const std::unique_lock lock(sessions_mutex_);
    for (const auto& id : forget) {
      const auto it = sessions_.find(id);
      if (it == sessions_.end()) continue;
      const std::lock_guard session_lock(it->second->mutex);
      if (SteadyClock::now() - it->second->last_used < idle) continue;  // used again meanwhile
      it->second->removed = true;
      sessions_.erase(it);
    }
  }
  if (evicted > 0)
    metrics_.add_counter("pss_robots_evicted_total", "Idle robots evicted from memory.", evicted);
  for (const auto& id : went) notify(id, RobotEvent::evicted);
  return evicted;
}

void Service::set_robot_listener(RobotListener listener) {
  const std::unique_lock lock(listener_mutex_);
  listener_ = std::move(listener);
}

void Service::notify(const std::string& robot, RobotEvent event) const {
  const std::shared_lock lock(listener_mutex_);
  if (listener_) listener_(robot, event);
}

void Service::run_evictions() {
  // a few sweeps per eviction period, at most one a second
  const auto period =
      std::chrono::duration<double>(std::clamp(options_.idle_evict / 4.0, 0.05, 1.0));
  std::unique_lock lock(evict_mutex_);
  while (!evict_wake_.wait_for(lock, period, [this] { return stopping_; })) {
    lock.unlock();
    evict_idle();
    lock.lock();
  }
}

std::vector<std::string> Service::robot_ids() const {
  const std::shared_lock lock(sessions_mutex_);
  std::vector<std::string> ids;
  for (const auto& [id, s] : sessions_) ids.push_back(id);
  return ids;
}

std::size_t Service::robots_in_memory() const {
  std::vector<SessionPtr> all;
  {
    const std::shared_lock lock(sessions_mutex_);
    for (const auto& [id, s] : sessions_) all.push_back(s);
  }
  std::size_t n = 0;
  for (const SessionPtr& s : all) {
    const std::lock_guard lock(s->mutex);
    n += s->recent_loaded ? 1 : 0;
  }
  return n;
}

std::string Service::robots_json() const {
  // the sessions first, then each one's state on its own: no lock is held while taking another
  std::vector<SessionPtr> all;
  {
    const std::shared_lock lock(sessions_mutex_);
    for (const auto& [id, s] : sessions_) all.push_back(s);
  }
  const double t = now();
  nlohmann::ordered_json robots = nlohmann::ordered_json::array();
  for (const SessionPtr& s : all) {
    std::optional<SyncMessage> newest;
    std::uint64_t accepted = 0, older = 0, duplicate = 0;
    {
      const std::lock_guard lock(s->mutex);
      newest = s->newest;
      accepted = s->accepted;
      older = s->older;
      duplicate = s->duplicate;
    }
    if (!newest) continue;
    robots.push_back({{"id", s->id},
                      {"sync", to_json(*newest)},
                      {"accepted", accepted},
                      {"dropped_older", older},
                      {"dropped_duplicate", duplicate},
                      {"since_sync", t - newest->stamp}});
  }
  return nlohmann::ordered_json{{"robots", robots}}.dump();
}

std::unique_ptr<SyncSlice> Service::syncs(std::string_view robot, std::optional<double> from,
                                          std::optional<double> to, std::size_t limit) const {
  if (from && to && *from > *to)
    throw ServiceError(400, "from: " + format_exact(*from) + " is after to: " + format_exact(*to));
  const SessionPtr s = find(robot);
  if (s == nullptr) throw ServiceError(404, "no robot '" + std::string(robot) + "'");
  // from the log, read as it is sent, or from the stream; no lock is held
  if (store_) return store_->slice(s->id, from, to, limit);
  if (options_.bus) return options_.bus->slice(s->id, from, to, limit);
  // from memory: copied out under the lock, written out after
  std::vector<SyncMessage> taken;
  std::optional<double> next_from;
  {
    const std::lock_guard lock(s->mutex);
    for (const auto& m : s->history) {
      if ((from && m.stamp < *from) || (to && m.stamp > *to)) continue;
      if (taken.size() == limit) {
        next_from = m.stamp;
        break;
      }
      taken.push_back(m);
    }
  }
  std::string text;
  for (const auto& m : taken) text += to_json(m).dump() + "\n";
  return std::make_unique<SyncSlice>(std::move(text), taken.size(), next_from);
}

}  // namespace pss
