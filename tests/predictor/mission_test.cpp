#include "pss/predictor/mission.hpp"

#include <gtest/gtest.h>

#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

std::string error_of(const std::string& text) {
  static const auto world = test::box_room(6.0f, 4.0f);
  try {
    parse_mission(text, *world, "m.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Mission, ParsesStartAndGoals) {
  const auto world = test::box_room(6.0f, 4.0f);
  const Mission m = parse_mission(R"({"start":{"x":1,"y":1,"theta":0.5},
      "goals":[{"x":5,"y":3,"dwell":4},{"x":2,"y":2}]})",
                                  *world, "m.json");
  EXPECT_DOUBLE_EQ(m.start.theta, 0.5);
  ASSERT_EQ(m.goals.size(), 2u);
  EXPECT_DOUBLE_EQ(m.goals[0].dwell, 4.0);
  EXPECT_DOUBLE_EQ(m.goals[1].dwell, 0.0);  // dwell defaults to 0
}

TEST(Mission, BadMissionsNameTheGoalOrLine) {
  EXPECT_EQ(error_of(R"({"start":{"x":1,"y":1},"goals":[]})"), "m.json: the goal list is empty");
  EXPECT_EQ(error_of(R"({"start":{"x":1,"y":1},"goals":[{"x":2,"y":2},{"x":50,"y":2}]})"),
            "m.json: goal 2 (50.00, 2.00) lies outside the map");
  EXPECT_EQ(error_of(R"({"start":{"x":1,"y":1},"goals":[{"x":-0.05,"y":2}]})"),
            "m.json: goal 1 (-0.05, 2.00) lies inside a wall");
  EXPECT_EQ(error_of(R"({"start":{"x":1,"y":1},"goals":[{"x":2,"y":2,"dwell":-1}]})"),
            "m.json: goal 1: 'dwell' must not be negative");
  EXPECT_EQ(error_of(R"({"start":{"x":1,"y":1},"goals":[{"x":2}]})"),
            "m.json: goal 1: missing 'y'");
  EXPECT_EQ(error_of(R"({"goals":[{"x":2,"y":2}]})"), "m.json: missing 'start' object");
  EXPECT_EQ(error_of(R"({"start":{"x":-9,"y":1},"goals":[{"x":2,"y":2}]})"),
            "m.json: start (-9.00, 1.00): pose lies outside the world");
  EXPECT_EQ(error_of("{\n\"start\": {\"x\": 1,\n\"y\": 1}\n\"goals\": []}")
                .rfind("m.json:4: malformed JSON", 0),
            0u);
  EXPECT_EQ(error_of("[1, 2]"), "m.json: a mission must be a JSON object");
  // a number beyond a double: nlohmann's out_of_range, not a parse error
  EXPECT_EQ(
      error_of(R"({"start":{"x":1e999,"y":1},"goals":[]})").rfind("m.json: malformed JSON", 0), 0u);
}

TEST(Mission, TheOfficeDeliveryMissionLoads) {
  const auto world = World::load(test::office_manifest());
  const Mission m = load_mission(
      test::models_dir() / ".." / "samples" / "missions" / "office-delivery.json", *world);
  EXPECT_EQ(m.goals.size(), 5u);  // five offices, as in the paper's Figure 4
}

TEST(Mission, MissingFile) {
  const auto world = test::box_room(6.0f, 4.0f);
  EXPECT_THROW(load_mission("/nonexistent/mission.json", *world), Error);
}

}  // namespace
}  // namespace pss
