// The robot sessions of the service, independent of any transport (HTTP and UDP both feed it).
// Each robot is a session holding its newest sync message (state-less sync, paper 3.5) and its
// own predictors, PSS and extrapolation. The predictors catch up with the accepted syncs when a
// state or frame is asked for (a robot nobody watches costs no planning) and step forward
// incrementally as viewers poll forward in time. All sessions share one constant World
// and one ValueIterationPlanner (its value-function cache is thread-safe); each session has its
// own mutex, so robots never wait for each other.
//
// A sync is validated whole (parse_sync, then the limits below) before it is compared with the
// newest one; older or duplicate messages are dropped and counted. With a data directory every
// accepted message is appended to DIR/robots/ID.jsonl (one write(2) of the whole line, so the
// line is in the kernel before the reply; the files are fsync'ed when the service closes) and a
// restart reloads each robot's newest message.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <vector>

#include "pss/predictor/predictor.hpp"
#include "pss/predictor/sync_message.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

class World;
class ValueIterationPlanner;
class Metrics;

// An expected failure with the HTTP status it answers (400, 401, 404, 409, 503, ...); the UDP
// intake counts and drops it.
class ServiceError : public Error {
 public:
  ServiceError(int status, const std::string& message) : Error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

struct ServiceOptions {
  double clock_offset = 0.0;              // robot time = server clock (Unix seconds) + offset
  std::optional<std::string> sync_token;  // when set, every sync must carry it
  std::filesystem::path data_dir;         // empty: nothing is written
  std::size_t memory_history = 1024;      // accepted syncs kept in memory per robot (no data dir)
  std::size_t max_robots = 1000;          // sessions; a sync for one more answers 503
  double max_horizon = 3600.0;            // s: the farthest a query may lie from the newest sync
  double limit_factor = 10.0;             // |v|, |omega|, accelerations above this x the robot's
  std::size_t live_predictors = 16;       // robots whose PSS rollout is kept between requests
  std::function<double()> clock;          // the server clock in seconds; default: Unix time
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

class Service {
 public:
  // `world` and `planner` must outlive the service. Reloads the data directory when given
  // (throws pss::Error when it cannot be created or read).
  Service(const World& world, const ValueIterationPlanner& planner, ServiceOptions options,
          Metrics& metrics);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // Validates and applies one sync message (JSON text). `robot` is the id from the URL; empty
  // for UDP, where the message's own "robot" field names it. `token` is what the sender
  // presented. Throws ServiceError: 400 invalid id or message, 401 token wrong or missing, 503
  // too many robots or the log cannot be written. Counts the outcome under `transport`.
  SyncResult submit_sync(std::string_view robot, std::string_view body,
                         std::optional<std::string_view> token, std::string_view transport);

  // The prediction of `robot` at robot time t (default: now). Throws ServiceError 400 for an
  // invalid id or a t that is not finite or lies more than max_horizon from the newest sync, 404
  // for an unknown robot. Without t the time is clamped into that window (Prediction::clamped).
  // `quantum` > 0 rounds t - stamp to a multiple of it (frames of nearby times are shared).
  Prediction predict(std::string_view robot, std::optional<double> t, bool want_pss,
                     bool want_extrapolation, double quantum = 0.0);

  // {"robots": [{"id", "sync", "accepted", "dropped_older", "dropped_duplicate", "since_sync"}]}
  std::string robots_json() const;
  // The accepted syncs of `robot` with from <= stamp <= to, JSONL, oldest first. Throws
  // ServiceError 400/404.
  std::string syncs_jsonl(std::string_view robot, std::optional<double> from,
                          std::optional<double> to) const;
  std::vector<std::string> robot_ids() const;

  double now() const;  // robot time: the clock plus the offset
  const World& world() const { return world_; }
  const ValueIterationPlanner& planner() const { return planner_; }
  const ServiceOptions& options() const { return options_; }
  bool requires_token() const { return options_.sync_token.has_value(); }

  // The message text checked against the world and robot limits (parse_sync plus the limits in
  // the file comment); throws ServiceError 400 naming the field.
  SyncMessage validate(std::string_view body) const;

 private:
  struct Session;
  Session& session_for_sync(const std::string& id);
  Session* find(std::string_view robot) const;
  void reload();
  void keep_live(Session* s);  // s was just asked for: it keeps its PSS predictor, the oldest not
  std::filesystem::path log_path(const std::string& id) const;

  const World& world_;
  const ValueIterationPlanner& planner_;
  ServiceOptions options_;
  Metrics& metrics_;
  mutable std::shared_mutex sessions_mutex_;
  std::map<std::string, std::unique_ptr<Session>, std::less<>> sessions_;
  std::mutex live_mutex_;
  std::list<Session*> live_;  // sessions holding a PSS predictor, most recently asked first
};

// Throws ServiceError 400 "`what`: ..." unless `text` is a finite number.
double parse_query_number(std::string_view text, std::string_view what);

}  // namespace pss
