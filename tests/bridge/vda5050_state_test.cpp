// VDA 5050 state messages as sync messages: every field DESIGN.md names, and every way a state
// can be unfit (each skipped with its reason, never a crash).
#include "pss/bridge/vda5050_state.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "gtest/gtest.h"

namespace pss::bridge {
namespace {

using nlohmann::json;

// a complete state of an AGV that is localised, driving and has an order
json state() {
  return json::parse(R"({
    "headerId": 42, "timestamp": "2024-05-01T12:00:00.25Z", "version": "2.0.0",
    "manufacturer": "Acme Robotics", "serialNumber": "agv/7",
    "orderId": "o1", "orderUpdateId": 0, "lastNodeId": "n1", "lastNodeSequenceId": 0,
    "nodeStates": [
      {"nodeId": "n2", "sequenceId": 2, "released": true},
      {"nodeId": "n3", "sequenceId": 4, "released": true,
       "nodePosition": {"x": 12.0, "y": 4.5, "theta": 0.0, "mapId": "hall"}},
      {"nodeId": "n4", "sequenceId": 6, "released": true,
       "nodePosition": {"x": 20.0, "y": 1.0, "mapId": "hall"}}],
    "edgeStates": [], "driving": true, "operatingMode": "AUTOMATIC",
    "agvPosition": {"x": 3.1, "y": -1.25, "theta": 1.571, "mapId": "hall",
                    "positionInitialized": true, "localizationScore": 0.9},
    "velocity": {"vx": 0.35, "vy": 0.0, "omega": 0.1},
    "batteryState": {"batteryCharge": 80.0, "charging": false},
    "errors": [], "safetyState": {"eStop": "NONE", "fieldViolation": false}
  })");
}

StateTranslation of(const json& j) {
  return translate_state(j.dump());
}

TEST(Vda5050State, EveryFieldBecomesItsSyncField) {
  const StateTranslation t = of(state());
  ASSERT_TRUE(t.sync) << t.detail;
  const SyncMessage& m = *t.sync;
  EXPECT_EQ(m.robot, "Acme_Robotics-agv_7");
  // 2024-05-01T12:00:00Z is 1714564800 s after the epoch (date -u -d ... +%s)
  EXPECT_DOUBLE_EQ(m.stamp, 1714564800.25);
  ASSERT_TRUE(m.seq);
  EXPECT_EQ(*m.seq, 42u);
  EXPECT_DOUBLE_EQ(m.pose.x, 3.1);
  EXPECT_DOUBLE_EQ(m.pose.y, -1.25);
  EXPECT_DOUBLE_EQ(m.pose.theta, 1.571);
  EXPECT_DOUBLE_EQ(m.v, 0.35);
  EXPECT_DOUBLE_EQ(m.omega, 0.1);
  // the first node with a position, not the first node
  ASSERT_TRUE(m.goal);
  EXPECT_DOUBLE_EQ(m.goal->x(), 12.0);
  EXPECT_DOUBLE_EQ(m.goal->y(), 4.5);
  EXPECT_FALSE(t.without_velocity);
  // what the server will be sent passes its validation
  EXPECT_NO_THROW(parse_sync(to_json(m)));
}

TEST(Vda5050State, OptionalPartsMayBeAbsent) {
  json j = state();
  j.erase("velocity");
  j.erase("headerId");
  j["nodeStates"] = json::array({json{{"nodeId", "n2"}, {"sequenceId", 2}}});
  const StateTranslation t = of(j);
  ASSERT_TRUE(t.sync) << t.detail;
  EXPECT_TRUE(t.without_velocity);
  EXPECT_EQ(t.sync->v, 0.0);
  EXPECT_EQ(t.sync->omega, 0.0);
  EXPECT_FALSE(t.sync->seq);
  EXPECT_FALSE(t.sync->goal);  // no node has a position: no destination
  j.erase("nodeStates");
  EXPECT_TRUE(of(j).sync);
}

TEST(Vda5050State, RobotIdsKeepOnlyIdCharacters) {
  EXPECT_EQ(vda5050_robot_id("KUKA", "KMP 600#1"), "KUKA-KMP_600_1");
  EXPECT_EQ(vda5050_robot_id("a_b-c", "Z9"), "a_b-c-Z9");
  EXPECT_EQ(vda5050_robot_id("Größe", "1"), "Gr____e-1");  // each byte of ö and ß is one `_`
  json j = state();
  j["manufacturer"] = std::string(40, 'm');
  j["serialNumber"] = std::string(30, 's');
  const StateTranslation t = of(j);
  EXPECT_FALSE(t.sync);
  EXPECT_EQ(t.reason, SkipReason::bad_robot_id);
}

// each unfit state: (what is wrong, the state, the reason expected)
struct Unfit {
  const char* what;
  std::string payload;
  SkipReason reason;
};

std::string with(const std::function<void(json&)>& change) {
  json j = state();
  change(j);
  return j.dump();
}

TEST(Vda5050State, UnfitStatesAreSkippedWithTheirReason) {
  const std::string full = state().dump();
  const std::vector<Unfit> cases = {
      {"truncated JSON", full.substr(0, full.size() / 2), SkipReason::malformed_json},
      {"empty payload", "", SkipReason::malformed_json},
      {"not JSON", "state: ok", SkipReason::malformed_json},
      {"not an object", "[1, 2]", SkipReason::bad_field},
      {"no agvPosition", with([](json& j) { j.erase("agvPosition"); }), SkipReason::no_position},
      {"position not initialized",
       with([](json& j) { j["agvPosition"]["positionInitialized"] = false; }),
       SkipReason::position_not_initialized},
      {"positionInitialized missing",
       with([](json& j) { j["agvPosition"].erase("positionInitialized"); }), SkipReason::bad_field},
      {"positionInitialized a string",
       with([](json& j) { j["agvPosition"]["positionInitialized"] = "true"; }),
       SkipReason::bad_field},
      {"agvPosition not an object", with([](json& j) { j["agvPosition"] = 3; }),
       SkipReason::bad_field},
      {"x a string", with([](json& j) { j["agvPosition"]["x"] = "3.1"; }), SkipReason::bad_field},
      {"theta missing", with([](json& j) { j["agvPosition"].erase("theta"); }),
       SkipReason::bad_field},
      {"x infinite (1e999 overflows a double)",
       [&] {
         std::string s = with([](json& j) { j["agvPosition"]["x"] = 12345.0; });
         return s.replace(s.find("12345.0"), 7, "1e999");
       }(),
       SkipReason::bad_field},
      {"vx a string", with([](json& j) { j["velocity"]["vx"] = "fast"; }), SkipReason::bad_field},
      {"velocity an array", with([](json& j) { j["velocity"] = json::array(); }),
       SkipReason::bad_field},
      {"goal x null", with([](json& j) { j["nodeStates"][1]["nodePosition"]["x"] = nullptr; }),
       SkipReason::bad_field},
      {"nodeStates an object", with([](json& j) { j["nodeStates"] = json::object(); }),
       SkipReason::bad_field},
      {"node not an object", with([](json& j) { j["nodeStates"][0] = "n2"; }),
       SkipReason::bad_field},
      {"no serialNumber", with([](json& j) { j.erase("serialNumber"); }), SkipReason::bad_field},
      {"empty serialNumber", with([](json& j) { j["serialNumber"] = ""; }), SkipReason::bad_field},
      {"manufacturer a number", with([](json& j) { j["manufacturer"] = 7; }),
       SkipReason::bad_field},
      {"headerId negative", with([](json& j) { j["headerId"] = -1; }), SkipReason::bad_field},
      {"no timestamp", with([](json& j) { j.erase("timestamp"); }), SkipReason::bad_timestamp},
      {"timestamp a number", with([](json& j) { j["timestamp"] = 1714564800; }),
       SkipReason::bad_timestamp},
      {"timestamp malformed", with([](json& j) { j["timestamp"] = "yesterday"; }),
       SkipReason::bad_timestamp},
      {"timestamp without zone", with([](json& j) { j["timestamp"] = "2024-05-01T12:00:00"; }),
       SkipReason::bad_timestamp},
  };
  for (const auto& c : cases) {
    const StateTranslation t = translate_state(c.payload);
    EXPECT_FALSE(t.sync) << c.what;
    EXPECT_EQ(to_string(t.reason), std::string(to_string(c.reason))) << c.what << ": " << t.detail;
    EXPECT_FALSE(t.detail.empty()) << c.what;
  }
}

TEST(Vda5050State, Iso8601TimesInUnixSeconds) {
  // the epoch, a leap day, fractions and offsets (offsets are east of UTC: subtract them)
  EXPECT_EQ(parse_iso8601("1970-01-01T00:00:00Z"), 0.0);
  EXPECT_EQ(parse_iso8601("2024-02-29T00:00:00Z"), 1709164800.0);
  EXPECT_EQ(parse_iso8601("2024-05-01T12:00:00.5Z"), 1714564800.5);
  EXPECT_EQ(parse_iso8601("2024-05-01T14:00:00+02:00"), 1714564800.0);
  EXPECT_EQ(parse_iso8601("2024-05-01T07:30:00-0430"), 1714564800.0);
  EXPECT_EQ(parse_iso8601("2024-05-01t12:00:00z"), 1714564800.0);
  // the fraction to the nanosecond; beyond it the digits are read and ignored
  EXPECT_DOUBLE_EQ(*parse_iso8601("2024-05-01T12:00:00.123456789123Z"), 1714564800.123456789);
  // not times
  for (const char* bad :
       {"", "2024-05-01", "2024-05-01T12:00Z", "2024-13-01T12:00:00Z", "2023-02-29T12:00:00Z",
        "2024-04-31T12:00:00Z", "2024-05-01T24:00:00Z", "2024-05-01T12:60:00Z",
        "2024-05-01T12:00:60Z", "2024-05-01T12:00:00.Z", "2024-05-01T12:00:00+2:00",
        "2024-05-01T12:00:00Z trailing", "2024-05-01 12:00:00Z", "２０２４-05-01T12:00:00Z"})
    EXPECT_FALSE(parse_iso8601(bad)) << bad;
}

TEST(Vda5050State, TheSampleStateIsTranslated) {
  std::ifstream in(std::string(PSS_SAMPLES_DIR) + "/vda5050/state.json");
  std::stringstream text;
  text << in.rdbuf();
  const StateTranslation t = translate_state(text.str());
  ASSERT_TRUE(t.sync) << t.detail;
  EXPECT_EQ(t.sync->robot, "Acme_Robotics-AGV-0042");
  EXPECT_DOUBLE_EQ(t.sync->stamp, 1714564800.25);
  EXPECT_DOUBLE_EQ(t.sync->v, 0.35);
  ASSERT_TRUE(t.sync->goal);
  EXPECT_DOUBLE_EQ(t.sync->goal->x(), 12.0);
}

}  // namespace
}  // namespace pss::bridge
