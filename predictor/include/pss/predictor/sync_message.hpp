// Sync messages (paper 3.5): what the robot sends to resynchronise the prediction — its
// localised pose, its velocities and accelerations, the planner's next goal and a time stamp.
// Synchronisation is state-less: only the newest message (by stamp) matters, so a message that
// is older than, or as old as, the newest one is dropped (and counted).
//
// One message is one JSON object (DESIGN.md, "Sync message"):
//   {"robot": "rhino", "stamp": 120.25, "seq": 42,
//    "pose": {"x": 3.10, "y": -1.25, "theta": 1.571},
//    "velocity": {"v": 0.35, "omega": 0.10},
//    "acceleration": {"v": 0.0, "omega": -0.05},
//    "goal": {"x": 12.0, "y": 4.5},
//    "path": [{"x": 3.5, "y": -1.2}, {"x": 4.0, "y": -1.0}, ..]}
// `stamp`, `pose` and `velocity` are required, the rest optional, unknown fields ignored. `path`
// is the robot's own plan in the map frame from its pose on (ROS: the global planner's
// nav_msgs/Path; VDA 5050: the order's nodes in sequence), at most kMostPathPoints points. A log
// is a `.jsonl` file of such objects, one a line, in the order they arrived. Stamps may be Unix
// times (about 1.7e9 s): they stay doubles, and time differences are taken as (t - stamp) first.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pss/predictor/motion_model.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

struct SyncMessage {
  std::string robot;                    // empty when the message names no robot
  double stamp = 0.0;                   // robot clock, seconds
  std::optional<std::uint64_t> seq;     // sender's sequence number, when it sends one
  Pose2 pose;                           // localised pose (REP-103)
  double v = 0.0;                       // "velocity": translational, m/s
  double omega = 0.0;                   //             rotational, rad/s
  Acceleration acceleration;            // commanded accelerations, 0 when absent
  std::optional<Eigen::Vector2d> goal;  // the planner's current goal, when it has one
  std::vector<Eigen::Vector2d> path;    // the robot's own plan, when it sends one (empty: none)

  RobotState state() const { return {pose, v, omega}; }
};

// the most points a sync's `path` may have
inline constexpr std::size_t kMostPathPoints = 1000;

// Whether `id` is a valid robot id: [A-Za-z0-9_-]{1,64}.
bool valid_robot_id(std::string_view id);

// Validates and reads one message. Throws pss::Error naming the field ("pose.theta: expected a
// finite number, got \"abc\"") on a missing required field, a wrong type or a non-finite number.
SyncMessage parse_sync(const nlohmann::json& j);
SyncMessage parse_sync(std::string_view text);  // also rejects malformed JSON

// The message as JSON in the same format (optional fields only when present; the acceleration
// always). parse_sync(to_json(m)) == m, doubles round-trip exactly.
nlohmann::json to_json(const SyncMessage& m);

// The messages of a `.jsonl` log, in file order. Blank lines are skipped. A malformed line
// throws pss::Error "NAME:LINE: what", unless `skipped_invalid` is given: then the line is
// skipped and counted there.
std::vector<SyncMessage> read_sync_log(std::istream& in, const std::string& name,
                                       std::size_t* skipped_invalid = nullptr);
// The same for a file; throws pss::Error naming the file when it cannot be read.
std::vector<SyncMessage> read_sync_log(const std::filesystem::path& path,
                                       std::size_t* skipped_invalid = nullptr);

// The accepted syncs of one robot, in strictly increasing stamp order, as a viewer keeps them:
// a message that is not newer than the newest one is dropped and counted.
class SyncLog {
 public:
  enum class Added { accepted, duplicate, older };

  Added add(SyncMessage m);

  // The newest message with stamp <= t, or nullptr when t is before the first one.
  const SyncMessage* at(double t) const;

  const std::vector<SyncMessage>& messages() const { return messages_; }
  std::size_t size() const { return messages_.size(); }
  bool empty() const { return messages_.empty(); }
  std::size_t dropped_duplicate() const { return dropped_duplicate_; }
  std::size_t dropped_older() const { return dropped_older_; }
  std::size_t dropped() const { return dropped_duplicate_ + dropped_older_; }

 private:
  std::vector<SyncMessage> messages_;
  std::size_t dropped_duplicate_ = 0;
  std::size_t dropped_older_ = 0;
};

}  // namespace pss
