// pss import carmen and pss evaluate as a user runs them: a log of a robot in a room becomes a
// map, a truth and sync streams; every run is scored, and the scores are reproduced by an
// independent path (pss predict replaying each run's syncs, and bins counted here); bad logs
// are one line naming the file and line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>

#include "pss/predictor/sync_message.hpp"
#include "server/run_process.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

namespace fs = std::filesystem;
using test::read_jsonl;
using test::run_pss;

// the range from (x, y) along angle a to the walls of the room [0, 10] x [0, 6]
double room_range(double x, double y, double a) {
  const double c = std::cos(a), s = std::sin(a);
  double r = 1e9;
  if (c > 1e-9) r = std::min(r, (10.0 - x) / c);
  if (c < -1e-9) r = std::min(r, -x / c);
  if (s > 1e-9) r = std::min(r, (6.0 - y) / s);
  if (s < -1e-9) r = std::min(r, -y / s);
  return r;
}

// A CARMEN log of a robot driving laps of an oval in the room, standing 4 s at the
// west end of every lap: a corrected laser scan every 2 s, odometry at 10 Hz that reads 5% short
// and is rebased on every corrected pose (as the corrected data sets are).
std::string room_log(double duration) {
  std::ostringstream log;
  log.precision(9);
  log << "# message formats defined: PARAM ODOM FLASER\nPARAM robot_frontlaser_offset 0.0\n";
  auto pose_at = [](double t) {
    // a lap: 4 s standing at (2, 3), then an oval of 3 m x 1.5 m half-axes round (5, 3), its
    // angle turning at 0.2 rad/s
    const double lap = 4.0 + 12.566 / 0.4;
    const double u = std::fmod(t, lap);
    if (u < 4.0) return Pose2{2.0, 3.0, -0.5 * std::numbers::pi};
    const double a = std::numbers::pi + 2.0 * std::numbers::pi * (u - 4.0) / (lap - 4.0);
    const double x = 5.0 + 3.0 * std::cos(a), y = 3.0 + 1.5 * std::sin(a);
    return Pose2{x, y, std::atan2(1.5 * std::cos(a), -3.0 * std::sin(a))};
  };
  Pose2 odom{0.0, 0.0, 0.0}, last = pose_at(0.0);
  for (int i = 0; i <= static_cast<int>(duration * 10.0); ++i) {
    const double t = 0.1 * i;
    const Pose2 p = pose_at(t);
    // odometry: the true increments, 5% short
    const double dx = p.x - last.x, dy = p.y - last.y;
    const double c = std::cos(odom.theta - last.theta), s = std::sin(odom.theta - last.theta);
    odom.x += 0.95 * (c * dx - s * dy);
    odom.y += 0.95 * (s * dx + c * dy);
    odom.theta = wrap_angle(odom.theta + wrap_angle(p.theta - last.theta));
    last = p;
    log << "ODOM " << odom.x << " " << odom.y << " " << odom.theta << " 0 0 0 " << t << " h " << t
        << "\n";
    if (i % 20 != 0) continue;
    log << "FLASER 181";
    for (int b = 0; b < 181; ++b)
      log << " "
          << room_range(p.x, p.y, p.theta - 0.5 * std::numbers::pi + b * std::numbers::pi / 180.0);
    log << " " << p.x << " " << p.y << " " << p.theta << " " << p.x << " " << p.y << " " << p.theta
        << " " << t << " h " << t << "\n";
    odom = p;  // rebased on the corrected pose
    log << "ODOM " << p.x << " " << p.y << " " << p.theta << " 0 0 0 0 h 0\n";
  }
  return log.str();
}

class ImportedRoom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // a folder of this process's own: ctest runs the tests of this suite side by side
    const fs::path own = test::output_dir() / ("room_" + std::to_string(::getpid()));
    fs::remove_all(own);
    fs::create_directories(own);
    dir_ = own / "imported";
    log_ = (own / "room-corrected.log").string();
    std::ofstream(log_) << room_log(300.0);
    const auto r = run_pss("import carmen " + log_ + " --out " + dir_.string() + " --runs 3");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static fs::path dir_;
  static std::string log_;
};
fs::path ImportedRoom::dir_;
std::string ImportedRoom::log_;

TEST_F(ImportedRoom, WritesTheMapTheTruthAndTheStreams) {
  for (const char* f : {"map.yaml", "map.pgm", "truth.jsonl", "import.json"})
    EXPECT_TRUE(fs::exists(dir_ / f)) << f;
  std::ifstream in(dir_ / "import.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["scans"], 151);
  EXPECT_EQ(j["robot"], "room-corrected");
  EXPECT_NEAR(j["duration_s"].get<double>(), 300.0, 1e-6);
  EXPECT_GT(j["path_length_m"].get<double>(), 100.0);
  // along the oval the speed is 0.2 rad/s times sqrt(9 sin^2 + 2.25 cos^2) of the angle, its
  // median 0.2 sqrt(5.625) = 0.474 m/s; the 10 Hz differences of the shaped truth within 0.02
  EXPECT_NEAR(j["speed"]["p50"].get<double>(), 0.474, 0.02);
  EXPECT_EQ(j["syncs_per_run"].size(), 3u);
  // the map is a world every command works on: the room's walls are walls
  const auto plan =
      run_pss("plan --world " + (dir_ / "map.yaml").string() + " --from 2,3 --to 8,3");
  ASSERT_EQ(plan.code, 0) << plan.err;
  EXPECT_TRUE(nlohmann::json::parse(plan.out)["reachable"].get<bool>());
  const auto wall =
      run_pss("plan --world " + (dir_ / "map.yaml").string() + " --from 10,3 --to 8,3");
  EXPECT_NE(wall.code, 0);
  // the truth: 10 Hz through every corrected pose (every 2 s here, on the 10 Hz grid)
  const auto truth = read_jsonl(dir_ / "truth.jsonl");
  ASSERT_EQ(truth.size(), 3001u);
  std::ifstream raw(log_);
  std::size_t checked = 0;
  for (std::string line; std::getline(raw, line);) {
    if (line.rfind("FLASER", 0) != 0) continue;
    std::istringstream words(line);
    std::string word;
    std::vector<std::string> f;
    while (words >> word) f.push_back(word);
    const double t = std::stod(f[f.size() - 3]), x = std::stod(f[183]), y = std::stod(f[184]);
    const auto& s = truth[static_cast<std::size_t>(std::llround(t * 10.0))];
    EXPECT_NEAR(s["t"].get<double>(), t, 1e-9);
    // the log's 9 significant digits
    EXPECT_NEAR(s["x"].get<double>(), x, 1e-6) << t;
    EXPECT_NEAR(s["y"].get<double>(), y, 1e-6) << t;
    ++checked;
  }
  EXPECT_EQ(checked, 151u);
  // the streams: a packet every 6 s, a quarter lost, goals ahead on the path or the stop
  for (int k = 0; k < 3; ++k) {
    const auto syncs = read_jsonl(dir_ / "runs" / std::to_string(k) / "syncs.jsonl");
    EXPECT_GT(syncs.size(), 30u);
    EXPECT_LT(syncs.size(), 50u);
    for (const auto& m : syncs) EXPECT_TRUE(m.contains("goal"));
  }
}

TEST_F(ImportedRoom, EvaluateScoresEveryRunAsPssPredictReplaysIt) {
  const fs::path dir = dir_.parent_path() / "evaluated";
  fs::remove_all(dir);
  fs::copy(dir_, dir, fs::copy_options::recursive);
  const std::string world = (dir / "map.yaml").string();
  const auto r = run_pss("evaluate --world " + world + " --runs " + dir.string() +
                         " --predictors pss,extrapolation,pursuit --no-plots");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(dir / "results.json");
  const auto results = nlohmann::json::parse(in);
  EXPECT_EQ(results["runs"], 3);
  EXPECT_EQ(results["import"]["scans"], 151);
  EXPECT_TRUE(results["comparisons"].contains("pss_vs_extrapolation"));
  EXPECT_TRUE(results["comparisons"].contains("pss_vs_pursuit"));

  for (const std::string name : {"pss", "extrapolation", "pursuit"}) {
    std::vector<double> sum(20, 0.0);
    std::vector<std::size_t> samples(20, 0);
    std::vector<std::set<std::pair<int, std::string>>> gaps(20);
    for (int k = 0; k < 3; ++k) {
      const fs::path run = dir / "runs" / std::to_string(k);
      const auto lines = read_jsonl(run / (name + ".jsonl"));
      ASSERT_FALSE(lines.empty());
      // replayed by pss predict at the same times: the same lines
      std::string times;
      for (const auto& l : lines) times += nlohmann::json(l["t"].get<double>()).dump() + "\n";
      const auto replay = run_pss(
          "predict --world " + world + " --syncs " + (run / "syncs.jsonl").string() + " --times " +
          test::write_file("room_times_" + std::to_string(::getpid()) + ".txt", times) +
          " --predictor " + name);
      ASSERT_EQ(replay.code, 0) << replay.err;
      std::istringstream replayed(replay.out);
      for (const auto& l : lines) {
        std::string line;
        ASSERT_TRUE(std::getline(replayed, line));
        EXPECT_EQ(nlohmann::json::parse(line), l) << name << " run " << k;
      }
      // binned here: by time since the packet; a gap is the packet the sample starts from
      std::map<double, nlohmann::json> truth;
      for (const auto& t : read_jsonl(run / "truth.jsonl")) truth[t["t"].get<double>()] = t;
      for (const auto& l : lines) {
        const auto it = truth.find(l["t"].get<double>());
        ASSERT_NE(it, truth.end());
        const double since = l["since_sync"].get<double>();
        const int bin = static_cast<int>(std::floor(since));
        if (bin < 0 || bin >= 20) continue;
        sum[bin] += std::hypot(l["x"].get<double>() - it->second["x"].get<double>(),
                               l["y"].get<double>() - it->second["y"].get<double>());
        ++samples[bin];
        // the packet's stamp, to the microsecond, names the gap
        gaps[bin].insert({k, std::to_string(std::llround((l["t"].get<double>() - since) * 1e6))});
      }
    }
    const auto& bins = results["predictors"][name]["by_gap"];
    for (int b = 0; b < 20; ++b) {
      EXPECT_EQ(bins[b]["samples"].get<std::size_t>(), samples[b]) << name << " bin " << b;
      EXPECT_EQ(bins[b]["n"].get<std::size_t>(), gaps[b].size()) << name << " bin " << b;
      // the same sums in another order: rounding only
      if (samples[b] > 0) {
        EXPECT_NEAR(bins[b]["mean"].get<double>(), sum[b] / samples[b], 1e-9) << name << " " << b;
      }
    }
  }
  EXPECT_TRUE(fs::exists(dir / "results.md"));
}

TEST_F(ImportedRoom, EvaluatePlotsWhicheverPredictorsItScores) {
  // the figures show the predictors scored: PSS alone (no extrapolation to draw beside it) plots
  // as well as the three (pss runs Debian's interpreter, for which python3-matplotlib is
  // installed, when there is one; without matplotlib it warns and plots nothing to test)
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  if (std::system((python + " -c 'import matplotlib' 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "python3 without matplotlib (scripts/setup.sh installs it)";
  for (const std::string predictors : {"pss", "pursuit,pss,extrapolation"}) {
    const fs::path dir = dir_.parent_path() / ("plotted-" + std::to_string(predictors.size()));
    fs::remove_all(dir);
    fs::copy(dir_, dir, fs::copy_options::recursive);
    const auto r = run_pss("evaluate --world " + (dir / "map.yaml").string() + " --runs " +
                           dir.string() + " --predictors " + predictors);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find("Traceback"), std::string::npos) << predictors << ": " << r.err;
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << predictors << ": " << r.err;
    for (const char* png : {"trajectories.png", "gap_closeup.png", "displacement_by_gap.png",
                            "displacement_by_distance.png"})
      // a drawn figure (axes, a map, lines: tens of kB), not an empty or truncated file
      EXPECT_GT(fs::file_size(dir / png), 1000u) << predictors << ": " << png;
  }
}

TEST_F(ImportedRoom, AScaledLogIsTheSameRobotInALargerBuilding) {
  // scripts/scale_carmen_log.sh (a large map to measure at scale): every distance 3 times as
  // long, the times the same
  const fs::path own = dir_.parent_path();
  const std::string scaled = (own / "room3.log.gz").string();
  const std::string script = PSS_SCALE_SCRIPT;
  ASSERT_EQ(std::system((script + " 3 " + log_ + " " + scaled).c_str()), 0);
  const fs::path out = own / "imported3";
  const auto r = run_pss("import carmen " + scaled + " --out " + out.string() + " --runs 3");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream a(dir_ / "import.json"), b(out / "import.json");
  const auto one = nlohmann::json::parse(a), three = nlohmann::json::parse(b);
  EXPECT_EQ(three["scans"], one["scans"]);
  EXPECT_EQ(three["duration_s"], one["duration_s"]);
  // the same shaping of the truth, three times as long: the poses written with 6 decimals
  EXPECT_NEAR(three["path_length_m"].get<double>(), 3.0 * one["path_length_m"].get<double>(),
              1e-3 * one["path_length_m"].get<double>());
  EXPECT_NEAR(three["speed"]["p50"].get<double>(), 3.0 * one["speed"]["p50"].get<double>(), 1e-2);
  // and a map of the room three times as large: a path across it, none from its east wall
  const auto plan =
      run_pss("plan --world " + (out / "map.yaml").string() + " --from 6,9 --to 24,9");
  ASSERT_EQ(plan.code, 0) << plan.err;
  EXPECT_TRUE(nlohmann::json::parse(plan.out)["reachable"].get<bool>());
  EXPECT_NE(run_pss("plan --world " + (out / "map.yaml").string() + " --from 30,9 --to 24,9").code,
            0);
  // bad arguments: one line, exit 2
  EXPECT_EQ(WEXITSTATUS(std::system((script + " x " + log_ + " /dev/null 2>/dev/null").c_str())),
            2);
}

TEST(ImportCli, BadLogsAreOneLineNamingTheFileAndLine) {
  const fs::path out = test::output_dir() / "import_bad";
  const std::string good = room_log(30.0);
  struct Case {
    std::string name, bytes, expected;
  };
  std::string corrupt_gz;
  {
    // a gzip stream of the good log, its middle overwritten
    const std::string gz = (test::output_dir() / "room_good.log.gz").string();
    std::ofstream(test::output_dir() / "room_good.log") << good;
    ASSERT_EQ(
        std::system(
            ("gzip -c " + (test::output_dir() / "room_good.log").string() + " > " + gz).c_str()),
        0);
    std::ifstream in(gz, std::ios::binary);
    corrupt_gz.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::string cut_gz = corrupt_gz.substr(0, corrupt_gz.size() / 2);
  for (std::size_t i = corrupt_gz.size() / 3; i < corrupt_gz.size() / 3 + 16; ++i)
    corrupt_gz[i] ^= 0x5a;
  const std::vector<Case> cases = {
      {"cut.log", good.substr(0, good.find("FLASER", good.size() / 2) + 100),
       ": FLASER needs 192 fields"},
      {"cut.log.gz", cut_gz, ": truncated gzip data"},
      {"corrupt.log.gz", corrupt_gz, ": corrupt gzip data"},
      {"few.log", good + "ODOM 1 2 3\n", ": ODOM needs 10 fields"},
      {"nan.log", "ODOM 1 2 nan 0 0 0 1 h 1\n" + good, ":1: ODOM theta: expected a finite number"},
      {"none.log", "ODOM 1 2 3 0 0 0 1 h 1\nNEFF 3\n", ": no corrected poses"},
      {"short.log", good.substr(0, good.find("\nFLASER", good.find("\nFLASER") + 1)),
       "less than one packet period"},
  };
  for (const auto& c : cases) {
    const auto path = test::output_dir() / c.name;
    std::ofstream(path, std::ios::binary) << c.bytes;
    const auto r = run_pss("import carmen " + path.string() + " --out " + out.string());
    EXPECT_EQ(r.code, 1) << c.name << ": " << r.err;
    EXPECT_EQ(test::line_count(r.err), 1) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(path.string()), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.name << ": " << r.err;
  }
  // and the command line itself
  EXPECT_EQ(run_pss("import carmen --out " + out.string()).code, 1);
  EXPECT_EQ(run_pss("import nonsense x --out " + out.string()).code, 1);
  EXPECT_EQ(run_pss("import carmen /nonexistent.log --out " + out.string()).code, 1);
  const auto loss = run_pss("import carmen " + test::write_file("g.log", good) + " --out " +
                            out.string() + " --loss 1");
  EXPECT_NE(loss.err.find("--loss must lie in [0, 1)"), std::string::npos) << loss.err;
}

TEST_F(ImportedRoom, TheGoalsAndThePlanAreWhatTheRuleSays) {
  const fs::path out = dir_.parent_path() / "regimes";
  // no goal at all
  auto r = run_pss("import carmen " + log_ + " --out " + (out / "none").string() +
                   " --runs 1 --goals none");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const auto& m : read_sync_log(out / "none" / "runs" / "0" / "syncs.jsonl")) {
    EXPECT_FALSE(m.goal);
    EXPECT_TRUE(m.path.empty());
  }
  // the next stop, and the route towards it at most 5 m, a point every 0.5 m
  r = run_pss("import carmen " + log_ + " --out " + (out / "plan").string() +
              " --runs 1 --goals stop --plan 5");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto syncs = read_sync_log(out / "plan" / "runs" / "0" / "syncs.jsonl");
  std::size_t with_plan = 0;
  for (const auto& m : syncs) {
    ASSERT_TRUE(m.goal);
    if (m.path.empty()) continue;
    ++with_plan;
    EXPECT_LE(m.path.size(), 10u);
    // each point 0.5 m on along the route (the room robot's path bends: no farther apart than
    // that, and the first no farther than that from the pose)
    EXPECT_LE(std::hypot(m.path[0].x() - m.pose.x, m.path[0].y() - m.pose.y), 0.5 + 1e-6);
    for (std::size_t i = 1; i < m.path.size(); ++i)
      EXPECT_LE((m.path[i] - m.path[i - 1]).norm(), 0.5 + 1e-6);
  }
  EXPECT_GT(with_plan, syncs.size() / 2);
  const auto import = nlohmann::json::parse(std::ifstream(out / "plan" / "import.json"));
  EXPECT_EQ(import["goal_rule"], "stop");
  EXPECT_EQ(import["plan"], 5.0);
  // --ahead is --goals waypoint:M, and the two together say the same thing twice: exit 2
  r = run_pss("import carmen " + log_ + " --out " + (out / "both").string() +
              " --goals stop --ahead 8");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(test::line_count(r.err), 1) << r.err;
  for (const char* bad : {"--goals sometimes", "--goals waypoint:-1", "--plan -1", "--plan x"}) {
    r = run_pss("import carmen " + log_ + " --out " + (out / "bad").string() + " " + bad);
    EXPECT_EQ(r.code, 1) << bad;
    EXPECT_EQ(test::line_count(r.err), 1) << bad << ": " << r.err;
  }
}

TEST(ImportCli, TheSharedLogsImport) {
  const auto log = test::shared_dir() / "data" / "carmen" / "aces-corrected.log.gz";
  if (!fs::exists(log)) GTEST_SKIP() << log << " is absent";
  const fs::path out = test::output_dir() / "aces";
  fs::remove_all(out);
  const auto r = run_pss("import carmen " + log.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scans"], 440);
  EXPECT_EQ(j["odometry_lines"], 7814);
  EXPECT_EQ(j["runs"], 6);
  // the README's span, and a Pioneer's speeds
  EXPECT_NEAR(j["duration_s"].get<double>(), 1318.0, 1.0);
  EXPECT_LT(j["speed"]["p99"].get<double>(), 1.5);
}

}  // namespace
}  // namespace pss
