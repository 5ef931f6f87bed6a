// pss plan, run as a user would.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "server/run_process.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::office_world;
using test::run_pss;

// the start pose of the bundled office, as "X,Y"
std::string office_start() {
  const auto world = World::load(test::office_manifest());
  return std::to_string(world->start()->x) + "," + std::to_string(world->start()->y);
}

TEST(CliPlan, PrintsAPathFromStartToGoal) {
  const auto world = World::load(test::office_manifest());
  const double x = world->start()->x, y = world->start()->y;
  const std::string from = std::to_string(x) + "," + std::to_string(y);
  const std::string to = std::to_string(x + 4.0) + "," + std::to_string(y);
  const auto r = run_pss("plan --world " + office_world() + " --from " + from + " --to " + to);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(test::line_count(r.out), 1);
  EXPECT_EQ(r.out.rfind("{\"reachable\":true,\"length\":", 0), 0u)
      << r.out;  // the order of the keys
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["reachable"].get<bool>());
  const auto& path = j["path"];
  ASSERT_GE(path.size(), 2u);
  // starts at the start, ends at the goal; the length is that of the polyline
  EXPECT_NEAR(path.front()[0].get<double>(), x, 1e-6);  // printed from the same decimal text
  EXPECT_NEAR(path.front()[1].get<double>(), y, 1e-6);
  EXPECT_NEAR(path.back()[0].get<double>(), x + 4.0, 1e-6);
  EXPECT_NEAR(path.back()[1].get<double>(), y, 1e-6);
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k)
    length += std::hypot(path[k][0].get<double>() - path[k - 1][0].get<double>(),
                         path[k][1].get<double>() - path[k - 1][1].get<double>());
  EXPECT_NEAR(j["length"].get<double>(), length, 1e-9);  // the JSON round-trips doubles
  // the same input gives the same output
  EXPECT_EQ(run_pss("plan --world " + office_world() + " --from " + from + " --to " + to).out,
            r.out);
}

// A ROS map of a 4 m x 3 m room with a closed box (2.5 .. 3.55 m x 0.75 .. 2.25 m) inside.
std::filesystem::path enclosed_map() {
  const auto dir = test::output_dir() / "plan_cli";
  std::filesystem::create_directories(dir);
  constexpr int kW = 80, kH = 60;
  std::ofstream pgm(dir / "enclosed.pgm");
  pgm << "P2\n" << kW << " " << kH << "\n255\n";
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const bool border = x < 2 || y < 2 || x >= kW - 2 || y >= kH - 2;
      const bool box =
          x >= 50 && x <= 70 && y >= 15 && y <= 44 && (x <= 51 || x >= 69 || y <= 16 || y >= 43);
      pgm << (border || box ? 0 : 254) << (x + 1 < kW ? " " : "\n");
    }
  }
  std::ofstream yaml(dir / "enclosed.yaml");
  yaml << "image: enclosed.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
          "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  return dir / "enclosed.yaml";
}

TEST(CliPlan, UnreachableGoalIsNotAnError) {
  const std::string map = enclosed_map().string();
  const auto r = run_pss("plan --world " + map + " --from 1.0,1.5 --to 3.025,1.525");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "{\"reachable\":false,\"length\":null,\"path\":[]}\n");
  // from inside the box the same goal is reachable
  const auto inside = run_pss("plan --world " + map + " --from 3.0,1.3 --to 3.025,1.525");
  ASSERT_EQ(inside.code, 0) << inside.err;
  EXPECT_TRUE(nlohmann::json::parse(inside.out)["reachable"].get<bool>()) << inside.out;
}

TEST(CliPlan, BadInputIsOneLineAndNonZero) {
  const std::string start = office_start();
  struct Case {
    std::string args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"plan --world " + office_world() + " --from 1,x --to 2,2", "--from"},
      {"plan --world " + office_world() + " --from 1 --to 2,2", "--from"},
      {"plan --world " + office_world() + " --from " + start + " --to nan,2", "--to"},
      {"plan --world " + office_world() + " --from " + start + " --to 500,2", "--to"},
      {"plan --world " + office_world() + " --from -500,2 --to " + start,
       "--from: pose lies outside the world"},
      {"plan --world " + office_world() + " --to 2,2", "--from"},
      {"plan --world /nonexistent/world.json --from 1,1 --to 2,2", "/nonexistent/world.json"},
  };
  for (const auto& c : cases) {
    const auto r = run_pss(c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_EQ(test::line_count(r.err), 1) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
}

TEST(CliPlan, StartInsideAWallIsAnError) {
  // find an occupied cell of the office grid and start there
  const auto world = World::load(test::office_manifest());
  const OccupancyGrid& grid = world->grid();
  std::optional<Eigen::Vector2d> wall;
  for (int y = 0; y < grid.height() && !wall; ++y)
    for (int x = 0; x < grid.width() && !wall; ++x)
      if (grid.occupied({x, y}) &&
          world->contains(grid.center_of({x, y}).x(), grid.center_of({x, y}).y()))
        wall = grid.center_of({x, y});
  ASSERT_TRUE(wall.has_value());
  const auto r = run_pss("plan --world " + office_world() + " --from " + std::to_string(wall->x()) +
                         "," + std::to_string(wall->y()) + " --to " + office_start());
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(test::line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--from: pose lies inside an obstacle"), std::string::npos) << r.err;
}

TEST(CliPlan, ARobotModelReplacesTheWorldsRobot) {
  // the B21 with a radius of 0.6 m: the office's 1 m doors are too narrow for it
  std::ifstream in(test::models_dir() / "b21" / "b21.json");
  nlohmann::json robot = nlohmann::json::parse(in);
  robot["radius"] = 0.6;
  robot["mesh"] = (test::models_dir() / "b21" / "b21.obj").string();
  const std::string wide = test::write_file("wide_robot.json", robot.dump());
  const std::string args =
      "plan --world " + office_world() + " --from " + office_start() + " --to 11.25,3.72";
  const auto b21 = run_pss(args);
  ASSERT_EQ(b21.code, 0) << b21.err;
  EXPECT_TRUE(nlohmann::json::parse(b21.out)["reachable"].get<bool>());
  const auto big = run_pss(args + " --robot-model " + wide);
  ASSERT_EQ(big.code, 0) << big.err;
  EXPECT_FALSE(nlohmann::json::parse(big.out)["reachable"].get<bool>());
  // a description that does not load is one line naming it
  const auto bad = run_pss(args + " --robot-model " + test::write_file("bad_robot.json", "{"));
  EXPECT_EQ(bad.code, 1);
  EXPECT_EQ(test::line_count(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("bad_robot.json"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace pss
