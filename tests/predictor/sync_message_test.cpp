// Sync messages: parsing with validation, the JSON round trip, .jsonl logs with line numbers,
// and the state-less log that keeps only newer messages.
#include "pss/predictor/sync_message.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace pss {
namespace {

using nlohmann::json;

const char* kFull = R"({"robot": "rhino", "stamp": 120.25, "seq": 42,
  "pose": {"x": 3.10, "y": -1.25, "theta": 1.571},
  "velocity": {"v": 0.35, "omega": 0.10},
  "acceleration": {"v": 0.0, "omega": -0.05},
  "goal": {"x": 12.0, "y": 4.5},
  "path": [{"x": 3.5, "y": -1.0}, {"x": 6.0, "y": 0.5}, {"x": 12.0, "y": 4.5}]})";

json minimal() {
  return json::parse(R"({"stamp": 1.5, "pose": {"x": 1, "y": 2, "theta": 0.5},
                         "velocity": {"v": 0.2, "omega": -0.1}})");
}

// the message of the error parse_sync throws for j
std::string error_of(const json& j) {
  try {
    parse_sync(j);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SyncMessage, ParsesEveryField) {
  const SyncMessage m = parse_sync(std::string_view(kFull));
  EXPECT_EQ(m.robot, "rhino");
  EXPECT_EQ(m.stamp, 120.25);
  ASSERT_TRUE(m.seq.has_value());
  EXPECT_EQ(*m.seq, 42u);
  EXPECT_EQ(m.pose.x, 3.10);
  EXPECT_EQ(m.pose.y, -1.25);
  EXPECT_EQ(m.pose.theta, 1.571);
  EXPECT_EQ(m.v, 0.35);
  EXPECT_EQ(m.omega, 0.10);
  EXPECT_EQ(m.acceleration.v, 0.0);
  EXPECT_EQ(m.acceleration.omega, -0.05);
  ASSERT_TRUE(m.goal.has_value());
  EXPECT_EQ(*m.goal, Eigen::Vector2d(12.0, 4.5));
}

TEST(SyncMessage, OptionalFieldsDefault) {
  const SyncMessage m = parse_sync(minimal());
  EXPECT_TRUE(m.robot.empty());
  EXPECT_FALSE(m.seq.has_value());
  EXPECT_EQ(m.acceleration.v, 0.0);
  EXPECT_EQ(m.acceleration.omega, 0.0);
  EXPECT_FALSE(m.goal.has_value());
  json j = minimal();
  j["goal"] = nullptr;  // an explicit null goal is no goal
  EXPECT_FALSE(parse_sync(j).goal.has_value());
  j["acceleration"] = {{"omega", 0.3}};  // a missing component is 0
  EXPECT_EQ(parse_sync(j).acceleration.v, 0.0);
  EXPECT_EQ(parse_sync(j).acceleration.omega, 0.3);
}

TEST(SyncMessage, UnknownFieldsAreIgnored) {
  json j = minimal();
  j["battery"] = 0.8;
  j["pose"]["covariance"] = {1, 2, 3};
  j["velocity"]["note"] = "fast";
  const SyncMessage m = parse_sync(j);
  EXPECT_EQ(m.pose.x, 1.0);
  EXPECT_EQ(m.v, 0.2);
}

TEST(SyncMessage, EachMissingRequiredFieldIsNamed) {
  const std::pair<std::vector<std::string>, std::string> cases[] = {
      {{"stamp"}, "stamp: missing (required)"},
      {{"pose"}, "pose: missing (required)"},
      {{"pose", "x"}, "pose.x: missing (required)"},
      {{"pose", "y"}, "pose.y: missing (required)"},
      {{"pose", "theta"}, "pose.theta: missing (required)"},
      {{"velocity"}, "velocity: missing (required)"},
      {{"velocity", "v"}, "velocity.v: missing (required)"},
      {{"velocity", "omega"}, "velocity.omega: missing (required)"},
  };
  for (const auto& [path, message] : cases) {
    json j = minimal();
    if (path.size() == 1)
      j.erase(path[0]);
    else
      j[path[0]].erase(path[1]);
    EXPECT_EQ(error_of(j), message);
  }
  json goal = minimal();
  goal["goal"] = {{"x", 1.0}};
  EXPECT_EQ(error_of(goal), "goal.y: missing (required)");
}

TEST(SyncMessage, WrongTypesAreNamed) {
  json j = minimal();
  j["stamp"] = "noon";
  EXPECT_EQ(error_of(j), "stamp: expected a finite number, got \"noon\"");
  j = minimal();
  j["pose"] = {1, 2, 3};
  EXPECT_EQ(error_of(j), "pose: expected an object, got [1,2,3]");
  j = minimal();
  j["velocity"]["v"] = true;
  EXPECT_EQ(error_of(j), "velocity.v: expected a finite number, got true");
  j = minimal();
  j["acceleration"] = 3;
  EXPECT_EQ(error_of(j), "acceleration: expected an object, got 3");
  j = minimal();
  j["goal"] = "office 3";
  EXPECT_EQ(error_of(j), "goal: expected an object, got \"office 3\"");
  j = minimal();
  j["seq"] = -1;
  EXPECT_EQ(error_of(j), "seq: expected a non-negative integer, got -1");
  j["seq"] = 1.5;
  EXPECT_EQ(error_of(j), "seq: expected a non-negative integer, got 1.5");
  j = minimal();
  j["robot"] = "no spaces";
  EXPECT_NE(error_of(j).find("robot: expected an id"), std::string::npos);
  j["robot"] = 7;
  EXPECT_NE(error_of(j).find("robot: expected an id"), std::string::npos);
  EXPECT_EQ(error_of(json::array()), "expected a JSON object, got []");
}

TEST(SyncMessage, NonFiniteNumbersAreRejected) {
  json j = minimal();
  j["pose"]["theta"] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_of(j), "pose.theta: expected a finite number, got null");
  j = minimal();
  j["velocity"]["omega"] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of(j), "velocity.omega: expected a finite number, got null");
  // JSON has no NaN literal; text that overflows a double is infinite
  EXPECT_THROW(parse_sync(std::string_view(R"({"stamp": NaN})")), Error);
  EXPECT_THROW(
      parse_sync(std::string_view(
          R"({"stamp": 1e999, "pose": {"x":0,"y":0,"theta":0}, "velocity": {"v":0,"omega":0}})")),
      Error);
}

TEST(SyncMessage, MalformedJsonSaysSo) {
  try {
    parse_sync(std::string_view("{\"stamp\": 1,"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("malformed JSON: ", 0), 0u) << e.what();
  }
}

TEST(SyncMessage, RoundTripsThroughJsonExactly) {
  SyncMessage m = parse_sync(std::string_view(kFull));
  m.stamp = 1712345678.123456;  // a Unix time keeps its microseconds
  const SyncMessage back = parse_sync(std::string_view(to_json(m).dump()));
  EXPECT_EQ(back.robot, m.robot);
  EXPECT_EQ(back.stamp, m.stamp);
  EXPECT_EQ(back.seq, m.seq);
  EXPECT_EQ(back.pose.x, m.pose.x);
  EXPECT_EQ(back.pose.theta, m.pose.theta);
  EXPECT_EQ(back.v, m.v);
  EXPECT_EQ(back.omega, m.omega);
  EXPECT_EQ(back.acceleration.omega, m.acceleration.omega);
  EXPECT_EQ(back.goal, m.goal);
  ASSERT_EQ(m.path.size(), 3u);
  EXPECT_EQ(back.path, m.path);
  // optional fields stay absent
  const json j = to_json(parse_sync(minimal()));
  EXPECT_FALSE(j.contains("robot"));
  EXPECT_FALSE(j.contains("seq"));
  EXPECT_FALSE(j.contains("goal"));
  EXPECT_FALSE(j.contains("path"));
  EXPECT_TRUE(j.contains("acceleration"));
}

TEST(SyncMessage, APathIsAnArrayOfAtMostAThousandFinitePoints) {
  json j = minimal();
  j["path"] = json::array();
  for (int i = 0; i < 1000; ++i) j["path"].push_back({{"x", 0.25 * i}, {"y", 1.0}});
  EXPECT_EQ(parse_sync(j).path.size(), 1000u);
  EXPECT_EQ(parse_sync(j).path[999], Eigen::Vector2d(249.75, 1.0));
  j["path"].push_back({{"x", 0.0}, {"y", 0.0}});
  EXPECT_EQ(error_of(j), "path: at most 1000 points, got 1001");
  j = minimal();
  j["path"] = {{{"x", 1.0}, {"y", std::numeric_limits<double>::quiet_NaN()}}};
  EXPECT_EQ(error_of(j), "path[0].y: expected a finite number, got null");
  j["path"] = {{{"x", 1.0}}};
  EXPECT_EQ(error_of(j), "path[0].y: missing (required)");
  j["path"] = "north";
  EXPECT_EQ(error_of(j), "path: expected an array of points, got \"north\"");
  j["path"] = {1.0, 2.0};
  EXPECT_EQ(error_of(j), "path[0]: expected an object, got 1.0");
  // null and [] are no plan
  j["path"] = nullptr;
  EXPECT_TRUE(parse_sync(j).path.empty());
  j["path"] = json::array();
  EXPECT_TRUE(parse_sync(j).path.empty());
}

TEST(SyncLogFile, ReadsLinesAndSkipsBlankOnes) {
  std::istringstream in(minimal().dump() + "\n\n  \n" + std::string(json::parse(kFull).dump()) +
                        "\r\n");
  const auto messages = read_sync_log(in, "s.jsonl");
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_EQ(messages[1].robot, "rhino");
}

TEST(SyncLogFile, AMalformedLineStopsWithItsNumber) {
  json bad = minimal();
  bad["pose"].erase("y");
  std::istringstream in(minimal().dump() + "\n\n" + bad.dump() + "\n" + minimal().dump() + "\n");
  try {
    read_sync_log(in, "s.jsonl");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "s.jsonl:3: pose.y: missing (required)");
  }
  std::istringstream garbage("not json\n");
  EXPECT_THROW(read_sync_log(garbage, "g.jsonl"), Error);
}

TEST(SyncLogFile, SkipInvalidSkipsAndCounts) {
  std::istringstream in(minimal().dump() + "\n{oops\n" + "[1]\n" + minimal().dump() + "\n");
  std::size_t skipped = 0;
  const auto messages = read_sync_log(in, "s.jsonl", &skipped);
  EXPECT_EQ(messages.size(), 2u);
  EXPECT_EQ(skipped, 2u);
}

TEST(SyncLogFile, AMissingFileIsNamed) {
  try {
    read_sync_log(std::filesystem::path("/nonexistent/s.jsonl"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/s.jsonl: cannot open the sync log");
  }
}

SyncMessage at_stamp(double stamp) {
  SyncMessage m;
  m.stamp = stamp;
  return m;
}

TEST(SyncLog, KeepsOnlyNewerMessagesAndCountsTheRest) {
  SyncLog log;
  EXPECT_EQ(log.add(at_stamp(10.0)), SyncLog::Added::accepted);
  EXPECT_EQ(log.add(at_stamp(16.0)), SyncLog::Added::accepted);
  EXPECT_EQ(log.add(at_stamp(16.0)), SyncLog::Added::duplicate);
  EXPECT_EQ(log.add(at_stamp(12.0)), SyncLog::Added::older);
  EXPECT_EQ(log.add(at_stamp(22.0)), SyncLog::Added::accepted);
  EXPECT_EQ(log.size(), 3u);
  EXPECT_EQ(log.dropped_duplicate(), 1u);
  EXPECT_EQ(log.dropped_older(), 1u);
  EXPECT_EQ(log.dropped(), 2u);
}

TEST(SyncLog, AtIsTheNewestMessageNotAfterT) {
  SyncLog log;
  const double base = 1.7e9;  // Unix times: the comparisons stay exact in doubles
  for (double s : {base + 0.25, base + 6.25, base + 12.25}) log.add(at_stamp(s));
  EXPECT_EQ(log.at(base), nullptr);
  EXPECT_EQ(log.at(base + 0.2499), nullptr);
  EXPECT_EQ(log.at(base + 0.25)->stamp, base + 0.25);
  EXPECT_EQ(log.at(base + 6.2)->stamp, base + 0.25);
  EXPECT_EQ(log.at(base + 6.25)->stamp, base + 6.25);
  EXPECT_EQ(log.at(base + 100.0)->stamp, base + 12.25);
}

TEST(SyncMessage, RobotIds) {
  EXPECT_TRUE(valid_robot_id("rhino"));
  EXPECT_TRUE(valid_robot_id("B21_r-2"));
  EXPECT_FALSE(valid_robot_id(""));
  EXPECT_FALSE(valid_robot_id("a/b"));
  EXPECT_FALSE(valid_robot_id(std::string(65, 'a')));
  EXPECT_TRUE(valid_robot_id(std::string(64, 'a')));
}

}  // namespace
}  // namespace pss
