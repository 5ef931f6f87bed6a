// pss frames as a user runs it: the files of the paper's Figure 8, the poses in frames.json
// against the interpolated truth and `pss predict`, the contact sheet's size, the frames before
// the first sync and the error paths.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "pss/renderer/contact_sheet.hpp"
#include "pss/renderer/image.hpp"
#include "server/run_process.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using nlohmann::json;
using test::lines_of;
using test::office_world;
using test::run_pss;
using test::write_file;

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = test::output_dir() / name;
  std::filesystem::remove_all(dir);
  return dir;
}

// the robot drives along the office corridor from x = 3 to x = 8 at 0.5 m/s, t = 0 .. 10,
// sampled every 0.5 s
std::string straight_truth() {
  std::string text;
  for (int i = 0; i <= 20; ++i) {
    const double t = 0.5 * i;
    text +=
        json{{"t", t}, {"x", 3.0 + 0.5 * t}, {"y", 0.0}, {"theta", 0.0}, {"v", 0.5}}.dump() + "\n";
  }
  return text;
}

// syncs of the same drive at the given stamps
std::string straight_syncs(const std::vector<double>& stamps) {
  std::string text;
  for (const double t : stamps) {
    text += json{{"robot", "rhino"},
                 {"stamp", t},
                 {"pose", {{"x", 3.0 + 0.5 * t}, {"y", 0.0}, {"theta", 0.0}}},
                 {"velocity", {{"v", 0.5}, {"omega", 0.0}}},
                 {"goal", {{"x", 8.0}, {"y", 0.0}}}}
                .dump() +
            "\n";
  }
  return text;
}

json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

TEST(FramesCli, Help) {
  const auto r = run_pss("frames --help");
  EXPECT_EQ(r.code, 0);
  for (const char* option : {"--world", "--truth", "--syncs", "--from", "--to", "--every",
                             "--camera", "--width", "--height", "--gl", "--out"}) {
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
  }
  EXPECT_NE(run_pss("--help").out.find("\nframes "), std::string::npos);
}

TEST(FramesCli, WritesTheFigureWithTruthAndPredictorPoses) {
  const std::string truth = write_file("frames_truth.jsonl", straight_truth());
  const std::string syncs = write_file("frames_syncs.jsonl", straight_syncs({0.0, 4.0, 8.0}));
  const auto dir = fresh_dir("frames_straight");
  const auto r = run_pss("frames --world " + office_world() + " --truth " + truth + " --syncs " +
                         syncs + " --every 2 --width 160 --height 120 --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const json summary = json::parse(r.out);
  EXPECT_EQ(summary["frames"], 6);  // 0, 2, .. 10: the truth's span, its end included
  EXPECT_EQ(summary["out"], dir.string());

  for (int i = 0; i < 6; ++i) {
    for (const char* row : {"true", "extrapolation", "pss"}) {
      const auto png = dir / ("000" + std::to_string(i) + "-" + row + ".png");
      ASSERT_TRUE(std::filesystem::exists(png)) << png;
      const Image img = read_png(png);
      EXPECT_EQ(img.width, 160);
      EXPECT_EQ(img.height, 120);
    }
  }

  // the sheet: a label column and a label row around 3 x 6 cells (compose_contact_sheet's layout)
  const ContactSheetStyle style;
  const int label_w = text_width("extrapolated", style.scale);
  const Image sheet = read_png(dir / "sheet.png");
  EXPECT_EQ(sheet.width, label_w + 3 * style.margin + 6 * 160 + 5 * style.gap);
  EXPECT_EQ(sheet.height, text_height(style.scale) + 3 * style.margin + 3 * 120 + 2 * style.gap);

  // frames.json against the truth and against pss predict on the same syncs at the same times
  const json frames = read_json(dir / "frames.json");
  ASSERT_TRUE(frames.is_array());
  ASSERT_EQ(frames.size(), 6u);
  for (const char* kind : {"extrapolation", "pss"}) {
    const auto p = run_pss("predict --world " + office_world() + " --syncs " + syncs +
                           " --times 0:10:2 --predictor " + kind);
    ASSERT_EQ(p.code, 0) << p.err;
    const auto predicted = lines_of(p.out);
    ASSERT_EQ(predicted.size(), 6u);
    for (std::size_t i = 0; i < 6; ++i) {
      const json& pose = frames[i]["poses"][kind];
      // the same predictor on the same syncs; JSON round-trips doubles exactly
      EXPECT_EQ(pose["x"].get<double>(), predicted[i]["x"].get<double>()) << kind << " " << i;
      EXPECT_EQ(pose["y"].get<double>(), predicted[i]["y"].get<double>()) << kind << " " << i;
      EXPECT_EQ(pose["theta"].get<double>(), predicted[i]["theta"].get<double>())
          << kind << " " << i;
    }
  }
  // the extrapolation of a drive at constant speed is the drive itself: x = 3 + 0.5 t (a few
  // integration steps of rounding)
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR(frames[i]["poses"]["extrapolation"]["x"].get<double>(), 3.0 + 1.0 * i, 1e-9) << i;
  }
  for (std::size_t i = 0; i < 6; ++i) {
    const double t = 2.0 * static_cast<double>(i);
    EXPECT_EQ(frames[i]["t"].get<double>(), t);
    const json& pose = frames[i]["poses"]["true"];
    // linear interpolation of samples on a line: exact up to rounding of a few operations
    EXPECT_NEAR(pose["x"].get<double>(), 3.0 + 0.5 * t, 1e-12);
    EXPECT_EQ(pose["y"].get<double>(), 0.0);
    EXPECT_EQ(pose["theta"].get<double>(), 0.0);
  }
}

TEST(FramesCli, InterpolatesTheTruthBetweenSamplesByTheShortestTurn) {
  // two samples 1 s apart; the heading turns from 3.0 to -3.0 rad the short way, through pi
  const std::string truth =
      write_file("frames_turn_truth.jsonl",
                 json{{"t", 0.0}, {"x", 3.0}, {"y", 0.0}, {"theta", 3.0}}.dump() + "\n\n" +
                     json{{"t", 1.0}, {"x", 4.0}, {"y", 0.2}, {"theta", -3.0}}.dump() + "\n");
  const std::string syncs = write_file("frames_turn_syncs.jsonl", straight_syncs({0.0}));
  const auto dir = fresh_dir("frames_turn");
  const auto r =
      run_pss("frames --world " + office_world() + " --truth " + truth + " --syncs " + syncs +
              " --from 0.25 --to 0.75 --every 0.25 --width 32 --height 24 --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const json frames = read_json(dir / "frames.json");
  ASSERT_EQ(frames.size(), 3u);
  const double turn = 2.0 * std::numbers::pi - 6.0;  // the short way from 3.0 to -3.0
  for (std::size_t i = 0; i < 3; ++i) {
    const double f = 0.25 * static_cast<double>(i + 1);
    const json& pose = frames[i]["poses"]["true"];
    // a few roundings of numbers near 1..4
    EXPECT_NEAR(pose["x"].get<double>(), 3.0 + f, 1e-12);
    EXPECT_NEAR(pose["y"].get<double>(), 0.2 * f, 1e-12);
    // the heading is wrapped into [-pi, pi): compare it as an angle (pi and -pi are one)
    const double theta = pose["theta"].get<double>();
    EXPECT_GE(theta, -std::numbers::pi);
    EXPECT_LT(theta, std::numbers::pi);
    EXPECT_NEAR(std::remainder(theta - (3.0 + f * turn), 2.0 * std::numbers::pi), 0.0, 1e-12);
  }
}

TEST(FramesCli, TimesBeforeTheFirstSyncHaveNullPredictions) {
  const std::string truth = write_file("frames_late_truth.jsonl", straight_truth());
  const std::string syncs = write_file("frames_late_syncs.jsonl", straight_syncs({4.0, 8.0}));
  const auto dir = fresh_dir("frames_late");
  const auto r =
      run_pss("frames --world " + office_world() + " --truth " + truth + " --syncs " + syncs +
              " --to 4 --width 32 --height 24 --camera follow --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const json frames = read_json(dir / "frames.json");
  ASSERT_EQ(frames.size(), 3u);  // 0, 2, 4
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(frames[i]["poses"]["true"].is_object()) << i;
    EXPECT_TRUE(frames[i]["poses"]["extrapolation"].is_null()) << i;
    EXPECT_TRUE(frames[i]["poses"]["pss"].is_null()) << i;
    EXPECT_TRUE(std::filesystem::exists(dir / ("000" + std::to_string(i) + "-pss.png"))) << i;
  }
  // at the first sync both predictions are the sync's own pose
  for (const char* kind : {"extrapolation", "pss"}) {
    EXPECT_EQ(frames[2]["poses"][kind]["x"].get<double>(), 5.0) << kind;
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "sheet.png"));
}

TEST(FramesCli, BadInputIsOneLineAndAFailedExit) {
  const std::string truth = write_file("frames_err_truth.jsonl", straight_truth());
  const std::string syncs = write_file("frames_err_syncs.jsonl", straight_syncs({0.0, 4.0}));
  const std::string bad_json = write_file(
      "frames_err_bad.jsonl",
      json{{"t", 0.0}, {"x", 3.0}, {"y", 0.0}, {"theta", 0.0}}.dump() + "\n{\"t\": 1,\n");
  const std::string no_theta =
      write_file("frames_err_no_theta.jsonl",
                 json{{"t", 0.0}, {"x", 3.0}, {"y", 0.0}, {"theta", 0.0}}.dump() + "\n\n" +
                     json{{"t", 1.0}, {"x", 3.0}, {"y", 0.0}}.dump() + "\n");
  const std::string backwards =
      write_file("frames_err_backwards.jsonl",
                 json{{"t", 1.0}, {"x", 3.0}, {"y", 0.0}, {"theta", 0.0}}.dump() + "\n" +
                     json{{"t", 1.0}, {"x", 3.0}, {"y", 0.0}, {"theta", 0.0}}.dump() + "\n");
  const std::string two_robots = write_file(
      "frames_err_robots.jsonl", straight_syncs({0.0}) +
                                     json{{"robot", "other"},
                                          {"stamp", 1.0},
                                          {"pose", {{"x", 3.0}, {"y", 0.0}, {"theta", 0.0}}},
                                          {"velocity", {{"v", 0.0}, {"omega", 0.0}}}}
                                         .dump() +
                                     "\n");
  const std::string out = (test::output_dir() / "frames_err_out").string();
  const auto base = [&](const std::string& truth_path, const std::string& syncs_path) {
    return "frames --world " + office_world() + " --truth " + truth_path + " --syncs " +
           syncs_path + " ";
  };
  const std::string ok = base(truth, syncs);
  const struct {
    std::string args;
    std::string message;
  } cases[] = {
      {base("/nonexistent/truth.jsonl", syncs) + "--out " + out, "cannot open the truth log"},
      {base(truth, "/nonexistent/syncs.jsonl") + "--out " + out, "/nonexistent/syncs.jsonl"},
      {base(bad_json, syncs) + "--out " + out, "frames_err_bad.jsonl:2: not valid JSON"},
      {base(no_theta, syncs) + "--out " + out, "frames_err_no_theta.jsonl:3: no \"theta\""},
      {base(backwards, syncs) + "--out " + out, "frames_err_backwards.jsonl:2: t "},
      {base(truth, two_robots) + "--out " + out, "several robots"},
      {ok + "--every 0 --out " + out, "--every"},
      {ok + "--every -2 --out " + out, "--every"},
      {ok + "--every 0.01 --out " + out, "at most 500"},
      {ok + "--from 8 --to 4 --out " + out, "--from"},
      {ok + "--from -1 --out " + out, "--from: -1.000000 is outside"},
      {ok + "--to 10.5 --out " + out, "--to: 10.500000 is outside"},
      {ok + "--camera nowhere --width 32 --height 24 --out " + out, "nowhere"},
      {ok + "--width 0 --out " + out, "--width"},
      {ok + "--height 5000 --out " + out, "--height"},
      {ok + "--width 1000 --out " + out, "contact sheet"},
      {ok + "--gl vulkan --out " + out, "--gl"},
      {ok + "--out " + truth + "/frames", "--out: cannot create"},
      {ok, "--out"},
  };
  for (const auto& c : cases) {
    const auto r = run_pss(c.args);
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.err;
    EXPECT_EQ(test::line_count(r.err), 1) << c.args << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("pss frames: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args << "\n" << r.out;
  }
}

}  // namespace
}  // namespace pss
