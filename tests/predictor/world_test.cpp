#include "pss/predictor/world.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>

#include "test_util.hpp"

namespace pss {
namespace {

namespace fs = std::filesystem;

TEST(World, LoadsTheBundledOffice) {
  const auto world = World::load(test::office_manifest());
  EXPECT_EQ(world->name(), "office");
  EXPECT_EQ(world->robot().name, "b21");
  // the four materials of the office brief, each with its own sonar behaviour
  std::set<std::string> names;
  for (const auto& m : world->materials()) names.insert(m.name);
  for (const char* n : {"plaster", "glass", "wood", "metal"}) EXPECT_TRUE(names.contains(n)) << n;
  ASSERT_NE(world->camera("corridor"), nullptr);
  EXPECT_EQ(world->camera("no such camera"), nullptr);
  ASSERT_TRUE(world->start().has_value());
  EXPECT_FALSE(world->pose_problem(*world->start()).has_value());
  // a corridor of at least 30 m
  EXPECT_GE(world->area().sizes().x(), 30.0);
}

TEST(World, GlassDiffersFromPlasterForTheSonar) {
  const auto world = World::load(test::office_manifest());
  const Material* glass = nullptr;
  const Material* plaster = nullptr;
  for (const auto& m : world->materials()) {
    if (m.name == "glass") glass = &m;
    if (m.name == "plaster") plaster = &m;
  }
  ASSERT_TRUE(glass && plaster);
  EXPECT_NE(glass->sonar.theta0, plaster->sonar.theta0);
  EXPECT_LT(glass->opacity, 1.0f);
}

TEST(World, LoadsADirectoryWithAManifest) {
  const auto world = World::load(test::models_dir() / "office");
  EXPECT_EQ(world->name(), "office");
}

TEST(World, PoseProblems) {
  const auto world = test::box_room(4.0f, 3.0f);
  EXPECT_FALSE(world->pose_problem({2.0, 1.5, 0.0}).has_value());
  EXPECT_EQ(world->pose_problem({std::nan(""), 1.5, 0.0}).value_or(""), "pose is not finite");
  EXPECT_EQ(world->pose_problem({2.0, 1.5, INFINITY}).value_or(""), "pose is not finite");
  EXPECT_EQ(world->pose_problem({20.0, 1.5, 0.0}).value_or(""), "pose lies outside the world");
  EXPECT_EQ(world->pose_problem({-0.05, 1.5, 0.0}).value_or(""),
            "pose lies inside an obstacle");  // in the west wall
}

TEST(World, BareMeshGetsTheB21AndPlaster) {
  const fs::path obj = test::output_dir() / "world_test_bare.obj";
  std::ofstream(obj) << "v 0 0 0\nv 4 0 0\nv 4 0 2\nv 0 0 2\nf 1 2 3\nf 1 3 4\n";
  const auto world = World::load(obj);
  EXPECT_EQ(world->robot().name, "b21");
  ASSERT_EQ(world->materials().size(), 1u);
  EXPECT_NEAR(world->materials()[0].sonar.theta0, plaster_material().sonar.theta0,
              1e-12);  // copied
  EXPECT_TRUE(world->cameras().empty());
  EXPECT_FALSE(world->start().has_value());
}

class Manifest : public ::testing::Test {
 protected:
  // a copy of the office manifest with one change, written beside the office mesh
  std::string error_of(const std::function<void(nlohmann::json&)>& change) {
    std::ifstream in(test::office_manifest());
    nlohmann::json j = nlohmann::json::parse(in);
    change(j);
    const fs::path dir = test::output_dir() / "manifest_test";
    fs::create_directories(dir);
    for (const char* f : {"office.obj", "office.mtl"}) {
      fs::copy_file(test::models_dir() / "office" / f, dir / f,
                    fs::copy_options::overwrite_existing);
    }
    if (j.contains("robot") && j["robot"].is_string())
      j["robot"] = (test::models_dir() / "b21" / "b21.json").string();
    const fs::path path = dir / "world.json";
    std::ofstream(path) << j.dump(2);
    try {
      World::load(path);
    } catch (const Error& e) {
      const std::string m = e.what();
      return m.rfind(path.string(), 0) == 0 ? m.substr(path.string().size()) : m;
    }
    return "no error";
  }
};

TEST_F(Manifest, TheCopyItselfLoads) {
  EXPECT_EQ(error_of([](nlohmann::json&) {}), "no error");
}

TEST_F(Manifest, BadEntriesNameTheProblem) {
  EXPECT_EQ(error_of([](auto& j) { j.erase("mesh"); }), ": missing 'mesh'");
  EXPECT_EQ(error_of([](auto& j) { j["up"] = "x"; }), ": 'up' must be \"z\" or \"y\"");
  EXPECT_EQ(error_of([](auto& j) { j["scale"] = -1; }), ": 'scale' must be positive");
  EXPECT_EQ(error_of([](auto& j) { j["materials"].erase("glass"); }),
            ": the mesh uses material 'glass', which the manifest does not define");
  EXPECT_EQ(error_of([](auto& j) { j["default_material"] = "marble"; }),
            ": unknown default_material 'marble'");
  EXPECT_EQ(error_of([](auto& j) { j["grid"]["cell_size"] = 0; }),
            ": grid: 'cell_size' must be positive");
  EXPECT_EQ(error_of([](auto& j) {
              j["start"] = {{"x", -100}, {"y", 0}, {"theta", 0}};
            }),
            ": start: pose lies outside the world");
  EXPECT_EQ(error_of([](auto& j) { j["cameras"]["corridor"]["fov_deg"] = 200; }),
            ": camera 'corridor': 'fov_deg' must lie in (0, 180)");
  EXPECT_NE(
      error_of([](auto& j) { j["mesh"] = "missing.obj"; }).find("missing.obj: no such mesh file"),
      std::string::npos);
}

TEST(World, MissingAndCorruptFiles) {
  EXPECT_THROW(World::load("/nonexistent/world.json"), Error);
  const fs::path bad = test::output_dir() / "world_test_bad.json";
  std::ofstream(bad) << "{ not json";
  try {
    World::load(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(bad.string() + ": malformed JSON", 0), 0u);
  }
  // well-formed JSON whose number no double holds (found by the manifest fuzz target: it ended
  // the program, as nlohmann reports it as out_of_range, not as a parse error)
  std::ofstream(bad) << R"({"mesh": "office.obj", "scale": 1e7777})";
  try {
    World::load(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(bad.string() + ": malformed JSON", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace pss

namespace pss {
namespace {

TEST(World, TheInsideOfAThickWallIsAnObstacle) {
  // a wall 0.5 m thick and taller than the height band: its faces are projected, and its
  // inside is filled because a point there sees the backs of the faces around it
  TriangleMesh mesh;
  mesh.add_box({0, 0, -0.05f}, {6, 4, 0}, 0);  // floor
  mesh.add_box({2.0f, 0.5f, 0}, {2.5f, 3.5f, 2.6f}, 0);
  World world("wall", std::move(mesh), {plaster_material()},
              load_robot(test::models_dir() / "b21" / "b21.json"));
  EXPECT_EQ(world.pose_problem({2.25, 2.0, 0.0}).value_or(""), "pose lies inside an obstacle");
  EXPECT_FALSE(world.pose_problem({1.0, 2.0, 0.0}).has_value());
  EXPECT_FALSE(world.pose_problem({3.5, 2.0, 0.0}).has_value());
  // 10 x 60 cells of the wall, all of them
  EXPECT_EQ(world.grid().occupied_count(), 600u);
}

TEST(World, OfficeWallsAreSolidInTheGrid) {
  const auto world = World::load(test::office_manifest());
  // the middle of the partition between offices 1 and 2, and of the corridor's north wall
  EXPECT_EQ(world->pose_problem({4.5, 3.0, 0.0}).value_or(""), "pose lies inside an obstacle");
  EXPECT_EQ(world->pose_problem({3.0, 1.16, 0.0}).value_or(""), "pose lies inside an obstacle");
  EXPECT_FALSE(world->pose_problem({3.0, 0.0, 0.0}).has_value());
}

TEST(World, AManifestMayNameAMapAndItsRobot) {
  // a 4 m x 2 m ROS map walled round, a wall across its middle, named by a manifest with its own
  // robot,
  // a camera and a start pose
  const auto dir = test::output_dir() / "map_manifest";
  std::filesystem::create_directories(dir);
  {
    std::ofstream pgm(dir / "map.pgm", std::ios::binary);
    pgm << "P5\n40 20\n255\n";
    for (int r = 0; r < 20; ++r)
      for (int c = 0; c < 40; ++c) {
        const bool wall = (c == 20 && r > 4) || r == 0 || r == 19 || c == 0 || c == 39;
        pgm.put(static_cast<char>(wall ? 0 : 254));
      }
    std::ofstream(dir / "map.yaml") << "image: map.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n"
                                       "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    std::ifstream in(test::models_dir() / "b21" / "b21.json");
    nlohmann::json robot = nlohmann::json::parse(in);
    robot["name"] = "small";
    robot["radius"] = 0.15;
    robot["mesh"] = (test::models_dir() / "b21" / "b21.obj").string();
    std::ofstream(dir / "small.json") << robot.dump();
    std::ofstream(dir / "world.json")
        << R"({"name": "hall", "map": "map.yaml", "robot": "small.json",
               "cameras": {"over": {"position": [2, 1, 5], "look_at": [2, 1, 0]}},
               "start": {"x": 0.5, "y": 1.0, "theta": 0.0}})";
  }
  const auto world = World::load(dir / "world.json");
  EXPECT_DOUBLE_EQ(world->robot().radius, 0.15);
  ASSERT_NE(world->camera("over"), nullptr);
  ASSERT_TRUE(world->start().has_value());
  // the middle wall runs from the bottom to y = 1.5, leaving a gap below the top wall
  EXPECT_TRUE(world->grid().occupied(world->grid().cell_of({2.05, 1.0})));
  EXPECT_FALSE(world->grid().occupied(world->grid().cell_of({2.05, 1.7})));
  EXPECT_FALSE(world->grid().occupied(world->grid().cell_of({1.0, 1.0})));
  // --robot-model still wins over the manifest's robot
  const auto b21 = World::load(dir / "world.json", test::models_dir() / "b21" / "b21.json");
  EXPECT_DOUBLE_EQ(b21->robot().radius, 0.26);
  // not both
  std::ofstream(dir / "both.json") << R"({"map": "map.yaml", "mesh": "x.obj"})";
  EXPECT_THROW(World::load(dir / "both.json"), Error);
}

}  // namespace
}  // namespace pss
