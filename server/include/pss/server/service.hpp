// The robot sessions of the service, independent of any transport (HTTP and UDP both feed it).
// Each robot is a session holding its newest sync message (state-less sync, paper 3.5) and its
// own predictors, PSS and extrapolation. The predictors catch up with the accepted syncs when a
// state or frame is asked for (a robot nobody watches costs no planning): they learn() the syncs
// they have not seen but the newest and sync() the newest, so catching up, or rebuilding an
// evicted predictor from the last learning_window() syncs, plans once. All sessions share one
// constant World and one ValueIterationPlanner (its value-function cache is thread-safe).
//
// Locks: a session has two. Its state lock guards the newest sync, the recent syncs and the
// counters and is held only for short sections (taking a sync, listing, copying out); its
// predictor lock guards the predictors and is held while they roll out. Sync intake (HTTP and
// UDP) never takes a predictor lock, so a long rollout for one viewer delays neither syncs nor
// other robots; viewers of the same robot wait for each other. The predictor lock is taken
// before the state lock, never the other way round; the sessions map's lock is never held while
// taking a session's lock.
//
// A sync is validated whole (parse_sync, then the limits below) before it is compared with the
// newest one; older or duplicate messages are dropped and counted; one stamped more than
// max_future ahead of the server's robot-time clock is refused. With a data directory every
// accepted message is appended to the robot's log (SyncStore) before the reply, and a restart
// brings back each robot's newest message.
//
// With a sync bus (many replicas, sync_bus.hpp) the stream is the store instead: an accepted sync
// is published and acknowledged before the reply (503 while the stream is unreachable; viewing
// goes on from memory), the bus delivers every robot's newest message and then every new one
// (those of the other replicas too), and a robot's older syncs are read back from the stream.
//
// Memory: only the `live_predictors` robots asked for most recently keep their PSS rollout; a
// robot neither synced nor viewed for `idle_evict` seconds leaves memory: with a data directory
// or a bus only its newest sync and counters stay (for the robot list and the staleness check)
// and the rest comes back from its log or the stream on the next request; without either it is
// forgotten.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "pss/predictor/lru_cache.hpp"
#include "pss/predictor/predictor.hpp"
#include "pss/predictor/sync_message.hpp"
#include "pss/predictor/types.hpp"
#include "pss/server/service_error.hpp"
#include "pss/server/sync_store.hpp"

namespace pss {

class SyncBus;
struct StoredSync;

class World;
class ValueIterationPlanner;
class Metrics;

struct ServiceOptions {
  double clock_offset = 0.0;                  // robot time = server clock (Unix seconds) + offset
  std::optional<std::string> sync_token;      // when set, every sync must carry it
  std::filesystem::path data_dir;             // empty: nothing is written
  std::uint64_t log_max_bytes = 64ull << 20;  // a robot's log on disk at most this
  std::size_t memory_history = 1024;  // accepted syncs kept in memory per robot (no data dir)
  std::size_t max_robots = 1000;      // robots known; a sync for one more answers 503
  double max_horizon = 3600.0;        // s: the farthest a query may lie from the newest sync
  double max_future = 60.0;           // s: a sync stamped further ahead of now is refused
  double limit_factor = 10.0;         // |v|, |omega|, accelerations above this x the robot's
  std::size_t live_predictors = 16;   // robots whose PSS rollout is kept between requests
  double idle_evict = 600.0;      // s without sync or view before a robot leaves memory; 0: never
  SyncBus* bus = nullptr;         // not owned, outlives the service; set: the stream is the store
  std::function<double()> clock;  // the server clock in seconds; default: Unix time
};

// What became of one sync message.
struct SyncResult {
  bool accepted = false;
  std::string reason;  // "accepted", "duplicate" or "older"
  SyncMessage message;
  double newest_stamp = 0.0;
};

// One prediction of a robot, as state and frame.png need it.
struct Prediction {
  std::string robot;
  double t = 0.0;                // the robot time predicted for
  bool clamped = false;          // t (not given) was clamped to within max_horizon of the sync
  double requested_t = 0.0;      // the time asked for (the clock's, when no t was given)
  SyncMessage sync;              // the newest sync the prediction starts from
  std::uint64_t generation = 0;  // accepted syncs so far: changes with every new sync
  std::optional<PredictedState> pss, extrapolation;
};

// What became of a robot, for those who follow the fleet (the Foxglove server advertises and
// removes its channels): it appeared (its first sync was taken, or its first since it was
// evicted) or it was evicted (idle_evict).
enum class RobotEvent { appeared, evicted };
using RobotListener = std::function<void(const std::string& robot, RobotEvent event)>;

class Service {
 public:
  // `world` and `planner` must outlive the service. Reloads the data directory when given
  // (throws pss::Error when it cannot be created or read), or starts the bus's deliveries (and
  // returns once every robot's newest sync is in). Starts the thread that evicts idle robots when
  // idle_evict > 0.
  Service(const World& world, const ValueIterationPlanner& planner, ServiceOptions options,
          Metrics& metrics);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // Validates and applies one sync message (JSON text). `robot` is the id from the URL; empty
  // for UDP, where the message's own "robot" field names it. `token` is what the sender
  // presented. Throws ServiceError: 400 invalid id or message (or stamped too far ahead), 401
  // token wrong or missing, 503 too many robots or the log cannot be written (or the stream does
  // not acknowledge it). Counts the outcome under `transport`.
  SyncResult submit_sync(std::string_view robot, std::string_view body,
                         std::optional<std::string_view> token, std::string_view transport);

  // The prediction of `robot` at robot time t (default: now). Throws ServiceError 400 for an
  // invalid id or a t that is not finite or lies more than max_horizon from the newest sync, 404
  // for an unknown robot. Without t the time is clamped into that window (Prediction::clamped).
  // `quantum` > 0 rounds t - stamp to a multiple of it (frames of nearby times are shared).
  // `want_spread`: PSS's state has its spread (its ensemble is made on the first such request
  // and kept with the predictor; requests without it do not roll the ensemble out).
  Prediction predict(std::string_view robot, std::optional<double> t, bool want_pss,
                     bool want_extrapolation, double quantum = 0.0, bool want_spread = false);

  // {"robots": [{"id", "sync", "accepted", "dropped_older", "dropped_duplicate", "since_sync"}]}
  // (the counters count since the service started)
  std::string robots_json() const;
  // The accepted syncs of `robot` with from <= stamp <= to, oldest first, at most `limit`, read
  // as they are sent. Throws ServiceError 400/404.
  std::unique_ptr<SyncSlice> syncs(std::string_view robot, std::optional<double> from,
                                   std::optional<double> to, std::size_t limit) const;
  std::vector<std::string> robot_ids() const;
  // Tells `listener` of every robot that appears or is evicted from now on (robot_ids() has those
  // known before), on the thread that took the sync or evicted it, holding none of the service's
  // locks: it must return quickly. One listener at a time; null removes it, waiting for a call in
  // progress.
  void set_robot_listener(RobotListener listener);
  // robots whose syncs and predictors are in memory (not evicted)
  std::size_t robots_in_memory() const;

  // Evicts the robots idle for idle_evict seconds or more now (the eviction thread calls it);
  // returns how many went.
  std::size_t evict_idle();

  // how many recent syncs a predictor learns from (PSS asks for its learning_window())
  std::size_t learning_window() const { return window_; }

  double now() const;  // robot time: the clock plus the offset
  const World& world() const { return world_; }
  const ValueIterationPlanner& planner() const { return planner_; }
  const ServiceOptions& options() const { return options_; }
  bool requires_token() const { return options_.sync_token.has_value(); }

  // The message text checked against the world and robot limits (parse_sync plus the limits in
  // the file comment but the time); throws ServiceError 400 naming the field.
  SyncMessage validate(std::string_view body) const;

 private:
  struct Session;
  using SessionPtr = std::shared_ptr<Session>;
  SessionPtr session_for_sync(const std::string& id);
  SessionPtr find(std::string_view robot) const;
  void reload();
  void receive(const StoredSync& stored);  // a message the bus delivers
  SyncResult publish(const SessionPtr& s, const SyncMessage& m, std::string_view transport);
  void load_recent(Session& s);         // an evicted session's recent syncs, back from its log
  void keep_live(const SessionPtr& s);  // s was just asked for: it keeps its PSS predictor
  void run_evictions();
  void notify(const std::string& robot, RobotEvent event) const;

  const World& world_;
  const ValueIterationPlanner& planner_;
  ServiceOptions options_;
  Metrics& metrics_;
  std::size_t window_ = 1;
  std::unique_ptr<SyncStore> store_;  // null without a data directory
  mutable std::shared_mutex sessions_mutex_;
  std::map<std::string, SessionPtr, std::less<>> sessions_;
  std::mutex live_mutex_;
  LruCache<std::string, std::weak_ptr<Session>> live_;  // sessions holding a PSS predictor
  mutable std::shared_mutex listener_mutex_;  // held (shared) while the listener is called
  RobotListener listener_;
  // the eviction thread
  std::mutex evict_mutex_;
  std::condition_variable evict_wake_;
  bool stopping_ = false;
  std::thread evict_thread_;
};

}  // namespace pss
