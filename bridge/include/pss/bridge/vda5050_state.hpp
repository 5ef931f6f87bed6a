// VDA 5050 (the AGV interface standard, version 2) `state` messages as sync messages
// (DESIGN.md, "Live robots in: bridges"): the robot id is `<manufacturer>-<serialNumber>`
// (characters outside [A-Za-z0-9_-] become `_`), the pose `agvPosition` (none while
// `positionInitialized` is false), the velocity `velocity.vx` -> v and `velocity.omega`, the goal
// the `nodePosition` of the first entry of `nodeStates` that has one, the stamp `timestamp`
// (ISO 8601) in Unix seconds and `seq` the `headerId`. No transport here: the MQTT side is
// mqtt_subscriber.hpp.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "pss/predictor/sync_message.hpp"

namespace pss::bridge {

// Why a state message was not turned into a sync, one counter each.
enum class SkipReason {
  malformed_json,            // not JSON, or truncated
  bad_field,                 // a field of the wrong type, a non-finite number, a missing id
  no_position,               // no `agvPosition`
  position_not_initialized,  // `agvPosition.positionInitialized` false
  bad_timestamp,             // `timestamp` missing or not ISO 8601 with a time zone
  bad_robot_id,              // `<manufacturer>-<serialNumber>` longer than 64 characters
};
inline constexpr SkipReason kSkipReasons[] = {
    SkipReason::malformed_json,           SkipReason::bad_field,     SkipReason::no_position,
    SkipReason::position_not_initialized, SkipReason::bad_timestamp, SkipReason::bad_robot_id};
const char* to_string(SkipReason r);

// A state message translated: the sync, or why there is none (`detail` says which field).
struct StateTranslation {
  std::optional<SyncMessage> sync;
  SkipReason reason = SkipReason::malformed_json;  // when there is no sync
  std::string detail;
  bool without_velocity = false;  // no `velocity` (optional in VDA 5050): v and omega are 0
};

// One `state` message (the MQTT payload) as a sync message, or the reason it is skipped.
StateTranslation translate_state(std::string_view payload);

// `<manufacturer>-<serialNumber>` with every character outside [A-Za-z0-9_-] replaced by `_`
// (the result may be longer than a robot id may be).
std::string vda5050_robot_id(std::string_view manufacturer, std::string_view serial_number);

// An ISO 8601 date and time, `YYYY-MM-DDTHH:MM:SS[.fraction](Z|+HH:MM|-HH:MM|+HHMM|-HHMM)`, in
// Unix seconds; nothing when it is not one (a time without a zone is ambiguous, so not one).
std::optional<double> parse_iso8601(std::string_view text);

}  // namespace pss::bridge
