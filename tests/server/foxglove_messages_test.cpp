// The Foxglove channels' messages: the office's occupancy as foxglove.Grid cell for cell, a
// larger world's with coarser cells within the 4 MB of a message, the transforms and pose of a
// prediction, and a robot's scene with what it lacks deleted. Each message is also checked
// against the embedded schema of its channel: every field it sends is one the schema names.
#include "pss/server/foxglove_messages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "pss/server/foxglove_schemas.hpp"
#include "test_util.hpp"

namespace pss::foxglove {
namespace {

nlohmann::json schema(const std::string& name) {
  for (const auto& s : embedded_schemas())
    if (s.name == name) return nlohmann::json::parse(s.text);
  ADD_FAILURE() << "no schema " << name;
  return {};
}

// every key of `value` is a property of `schema`, down through objects and arrays
void names_only_schema_fields(const nlohmann::json& value, const nlohmann::json& schema,
                              const std::string& where) {
  if (value.is_object()) {
    ASSERT_TRUE(schema.contains("properties")) << where;
    for (const auto& [key, v] : value.items()) {
      ASSERT_TRUE(schema["properties"].contains(key)) << where << "." << key;
      names_only_schema_fields(v, schema["properties"][key], where + "." + key);
    }
  } else if (value.is_array()) {
    for (const auto& v : value) names_only_schema_fields(v, schema["items"], where + "[]");
  }
}

std::vector<std::uint8_t> from_base64(const std::string& text) {
  std::vector<std::uint8_t> out;
  std::uint32_t bits = 0;
  int n = 0;
  for (const char c : text) {
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    if (c >= '0' && c <= '9') v = c - '0' + 52;
    if (c == '+') v = 62;
    if (c == '/') v = 63;
    if (v < 0) continue;
    bits = (bits << 6) | static_cast<std::uint32_t>(v);
    if ((n += 6) >= 8) {
      n -= 8;
      out.push_back(static_cast<std::uint8_t>((bits >> n) & 0xFF));
    }
  }
  return out;
}

TEST(FoxgloveMessages, TheOfficeMapIsItsGridCellForCell) {
  const OccupancyGrid& grid = test::office().grid();
  const GridMessage m = map_message(grid, 12.5);
  EXPECT_EQ(m.factor, 1);
  EXPECT_LE(m.json.size(), kMaxMapBytes);
  const auto j = nlohmann::json::parse(m.json);
  names_only_schema_fields(j, schema("foxglove.Grid"), "grid");
  EXPECT_EQ(j["frame_id"], "map");
  EXPECT_EQ(j["timestamp"], nlohmann::json({{"sec", 12}, {"nsec", 500000000}}));
  EXPECT_EQ(j["column_count"], grid.width());
  EXPECT_EQ(j["row_stride"], grid.width());
  EXPECT_EQ(j["cell_stride"], 1);
  EXPECT_EQ(j["cell_size"]["x"], grid.cell_size());
  EXPECT_EQ(j["pose"]["position"]["x"], grid.origin().x());
  EXPECT_EQ(j["pose"]["position"]["y"], grid.origin().y());
  const auto cells = from_base64(j["data"]);
  ASSERT_EQ(cells.size(), grid.size());
  for (std::size_t i = 0; i < cells.size(); ++i)
    ASSERT_EQ(cells[i], grid.cells()[i] != 0 ? 100 : 0) << "cell " << i;
}

TEST(FoxgloveMessages, ALargerWorldGetsCoarserCellsWithin4MB) {
  // 4000 x 3000 cells at 5 cm (200 x 150 m): 12 M cells, 16 MB in base64 at one byte a cell
  OccupancyGrid grid(Eigen::Vector2d(-10.0, -5.0), 0.05, 4000, 3000);
  for (int x = 0; x < 4000; ++x) grid.set_occupied({x, 0});  // a wall along the bottom
  grid.set_occupied({3999, 2999});                           // the last cell
  grid.set_occupied({2001, 1501});                           // one cell alone
  const GridMessage m = map_message(grid, 1.0);
  EXPECT_LE(m.json.size(), kMaxMapBytes);
  // 2 x 2 merged leaves 3 M cells (4 MB in base64: just over), 3 x 3 leaves 1.33 M
  EXPECT_EQ(m.factor, 3);
  EXPECT_EQ(m.columns, 1334);
  EXPECT_EQ(m.rows, 1000);
  EXPECT_DOUBLE_EQ(m.cell_size, 0.15);
  const auto j = nlohmann::json::parse(m.json);
  const auto cells = from_base64(j["data"]);
  ASSERT_EQ(cells.size(), 1334u * 1000u);
  // a merged cell is occupied where any of its cells is, and only there
  std::size_t occupied = 0;
  for (const auto c : cells) occupied += c == 100 ? 1 : 0;
  EXPECT_EQ(occupied, 1334u + 2u);
  EXPECT_EQ(cells[999 * 1334 + 1333], 100);
  EXPECT_EQ(cells[500 * 1334 + 667], 100);
  // a budget no grid fits still ends, with everything in one cell
  const GridMessage tiny = map_message(grid, 1.0, 10);
  EXPECT_EQ(tiny.columns, 1);
  EXPECT_EQ(tiny.rows, 1);
}

TEST(FoxgloveMessages, TransformsAndPoseOfAPrediction) {
  const auto j = nlohmann::json::parse(
      transforms_message("r1", 3.25, Pose2{1.0, 2.0, M_PI / 2}, Pose2{1.5, 2.0, 0.0}));
  names_only_schema_fields(j, schema("foxglove.FrameTransforms"), "tf");
  ASSERT_EQ(j["transforms"].size(), 2u);
  const auto& pss = j["transforms"][0];
  EXPECT_EQ(pss["parent_frame_id"], "map");
  EXPECT_EQ(pss["child_frame_id"], "r1/base_link");
  EXPECT_EQ(pss["translation"], nlohmann::json({{"x", 1.0}, {"y", 2.0}, {"z", 0.0}}));
  // a quarter turn about z (the sine and cosine of pi / 4: equal to the last bits or nearly)
  EXPECT_NEAR(pss["rotation"]["z"].get<double>(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(pss["rotation"]["w"].get<double>(), std::sqrt(0.5), 1e-15);
  EXPECT_EQ(j["transforms"][1]["child_frame_id"], "r1/extrapolated");
  // without the extrapolation, PSS's frame alone
  EXPECT_EQ(
      nlohmann::json::parse(transforms_message("r1", 3.25, Pose2{}, std::nullopt))["transforms"]
          .size(),
      1u);

  const auto p = nlohmann::json::parse(pose_message(3.25, Pose2{1.0, 2.0, 0.0}));
  names_only_schema_fields(p, schema("foxglove.PoseInFrame"), "pose");
  EXPECT_EQ(p["frame_id"], "map");
  EXPECT_EQ(p["pose"]["position"]["x"], 1.0);
  EXPECT_EQ(p["pose"]["orientation"]["w"], 1.0);
}

std::set<std::string> ids_of(const nlohmann::json& list) {
  std::set<std::string> out;
  for (const auto& e : list) out.insert(e["id"].get<std::string>());
  return out;
}

TEST(FoxgloveMessages, TheSceneDrawsWhatTheRobotHasAndDeletesTheRest) {
  SceneInput in;
  in.robot = "r1";
  in.t = 10.0;
  in.pose = {2.0, 1.0, 0.0};
  in.radius = 0.3;
  in.height = 1.0;
  in.predicted_path = {{2.0, 1.0}, {4.0, 1.0}, {4.0, 3.0}};
  in.plan = {{2.0, 1.0}, {4.0, 3.0}};
  in.goal = Eigen::Vector2d(4.0, 3.0);
  in.spread = 0.5;
  const auto full = nlohmann::json::parse(scene_message(in));
  names_only_schema_fields(full, schema("foxglove.SceneUpdate"), "scene");
  EXPECT_EQ(ids_of(full["entities"]), (std::set<std::string>{"r1/robot", "r1/predicted_path",
                                                             "r1/plan", "r1/goal", "r1/spread"}));
  EXPECT_TRUE(full["deletions"].empty());
  for (const auto& e : full["entities"]) {
    if (e["id"] == "r1/robot") {
      // a cylinder of the robot's footprint standing on the floor
      const auto& c = e["cylinders"][0];
      EXPECT_EQ(c["size"], nlohmann::json({{"x", 0.6}, {"y", 0.6}, {"z", 1.0}}));
      EXPECT_EQ(c["pose"]["position"], nlohmann::json({{"x", 2.0}, {"y", 1.0}, {"z", 0.5}}));
    }
    if (e["id"] == "r1/predicted_path") {
      EXPECT_EQ(e["lines"][0]["points"].size(), 3u);
    }
    if (e["id"] == "r1/spread") {
      EXPECT_EQ(e["cylinders"][0]["size"]["x"], 1.0);
    }
  }

  // no plan, goal or spread: those entities are deleted, the robot stays
  SceneInput bare = in;
  bare.predicted_path.clear();
  bare.plan.clear();
  bare.goal.reset();
  bare.spread.reset();
  const auto j = nlohmann::json::parse(scene_message(bare));
  EXPECT_EQ(ids_of(j["entities"]), (std::set<std::string>{"r1/robot"}));
  EXPECT_EQ(ids_of(j["deletions"]),
            (std::set<std::string>{"r1/predicted_path", "r1/plan", "r1/goal", "r1/spread"}));
  for (const auto& d : j["deletions"]) EXPECT_EQ(d["type"], 0);
}

TEST(FoxgloveMessages, EverySchemaIsNamedByItsTitle) {
  std::set<std::string> names;
  for (const auto& s : embedded_schemas()) {
    const auto j = nlohmann::json::parse(s.text);
    EXPECT_EQ(j["title"], s.name);
    EXPECT_EQ(j["type"], "object");
    names.insert(std::string(s.name));
  }
  EXPECT_EQ(names, (std::set<std::string>{"foxglove.FrameTransforms", "foxglove.Grid",
                                          "foxglove.PoseInFrame", "foxglove.SceneUpdate",
                                          "pss.SyncMessage"}));
}

}  // namespace
}  // namespace pss::foxglove
