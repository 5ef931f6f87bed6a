// pss frames: the paper's Figure 8 (section 4) as files. At each of a series of times it renders
// the true robot (from the truth log of `pss simulate`) and the extrapolated and PSS predictions
// (from the sync log, exactly as `pss predict` replays it), one PNG each, a labelled contact
// sheet (rows true / extrapolated / PSS, a column per time) and frames.json with the poses.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <system_error>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/evaluation.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/predictor.hpp"
#include "pss/predictor/scene.hpp"
#include "pss/predictor/sync_message.hpp"
#include "pss/predictor/world.hpp"
#include "pss/renderer/camera.hpp"
#include "pss/renderer/contact_sheet.hpp"
#include "pss/renderer/image.hpp"
#include "pss/renderer/renderer.hpp"

namespace pss::cli {

namespace {

// enough for any sheet a person looks at; every frame is three renders
constexpr std::size_t kMaxFrames = 500;

// the three rows of the figure: the frames.json key (also the file suffix), label and tint
struct Row {
  const char* key;
  const char* label;
  Eigen::Vector4f tint;
};
const Row kRows[] = {
    {"true", "true", Eigen::Vector4f(1.0f, 1.0f, 1.0f, 0.0f)},  // the model's own colours
    {"extrapolation", "extrapolated", Eigen::Vector4f(0.98f, 0.55f, 0.10f, 0.45f)},
    {"pss", "PSS", Eigen::Vector4f(0.20f, 0.45f, 0.95f, 0.45f)},
};

// T0, T0 + every, ... while not past T1 by more than rounding
std::vector<double> frame_times(double from, double to, double every) {
  const double count = std::floor((to - from) / every + 1e-9) + 1.0;
  if (count > static_cast<double>(kMaxFrames)) {
    throw Error("--every: " + std::to_string(static_cast<long long>(count)) +
                " frames from --from to --to; at most " + std::to_string(kMaxFrames));
  }
  std::vector<double> times(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < times.size(); ++i) times[i] = from + static_cast<double>(i) * every;
  return times;
}

// the one robot of the sync log, in accepted order
SyncLog single_robot_log(const std::vector<SyncMessage>& messages, const std::string& name) {
  if (messages.empty()) throw Error(name + ": no sync messages");
  SyncLog log;
  for (const auto& m : messages) {
    if (m.robot != messages.front().robot)
      throw Error(name + " holds syncs of several robots ('" + messages.front().robot + "', '" +
                  m.robot + "'); pss frames replays one");
    log.add(m);
  }
  return log;
}

// "t = 12.0 s"
std::string column_label(double t) {
  char text[64];
  std::snprintf(text, sizeof text, "t = %.1f s", t);
  return text;
}

// The contact sheet's size, as compose_contact_sheet lays it out, so that a sheet too large is
// refused before anything is rendered.
void check_sheet_size(std::size_t columns, int width, int height) {
  const ContactSheetStyle style;
  int label_w = 0;
  for (const Row& r : kRows) label_w = std::max(label_w, text_width(r.label, style.scale));
  const long rows = std::size(kRows), cols = static_cast<long>(columns);
  const long sheet_w = label_w + 3L * style.margin + cols * width + (cols - 1) * style.gap;
  const long sheet_h =
      text_height(style.scale) + 3L * style.margin + rows * height + (rows - 1) * style.gap;
  if (sheet_w > kMaxImageSize || sheet_h > kMaxImageSize) {
    throw Error("the contact sheet of " + std::to_string(columns) + " frames of " +
                std::to_string(width) + " x " + std::to_string(height) + " would be " +
                std::to_string(sheet_w) + " x " + std::to_string(sheet_h) + " pixels, over " +
                std::to_string(kMaxImageSize) +
                ": use a larger --every, a shorter --from/--to "
                "or smaller --width/--height");
  }
}

nlohmann::ordered_json pose_json(const std::optional<Pose2>& pose) {
  if (!pose) return nullptr;
  return {{"x", pose->x}, {"y", pose->y}, {"theta", pose->theta}};
}

// "0007"
std::string frame_index(std::size_t i) {
  char text[24];
  std::snprintf(text, sizeof text, "%04zu", i);
  return text;
}

// the frames' times: --from, --to and --every within the truth's span
std::vector<double> times_of(const Args& args, const std::vector<TruthSample>& truth,
                             double every) {
  const double first = truth.front().t, last = truth.back().t;
  const double from = args.number_or("from", first);
  const double to = args.number_or("to", last);
  const auto span =
      "the truth's span [" + std::to_string(first) + ", " + std::to_string(last) + "]";
  if (from < first || from > last)
    throw Error("--from: " + std::to_string(from) + " is outside " + span);
  if (to < first || to > last) throw Error("--to: " + std::to_string(to) + " is outside " + span);
  if (from > to)
    throw Error("--from " + std::to_string(from) + " is after --to " + std::to_string(to));
  return frame_times(from, to, every);
}

void make_directory(const std::filesystem::path& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (!std::filesystem::is_directory(out))
    throw Error("--out: cannot create the directory '" + out.string() + "'" +
                (ec ? " (" + ec.message() + ")" : ""));
}

// the camera's name, checked once (make_camera throws for one the world does not have)
std::string checked_camera(const World& world, std::string name, const Pose2& pose, double aspect) {
  make_camera(world, name, pose, aspect);
  return name;
}

// The figure's renders: the world, the camera (checked once), the two predictors replaying the
// log and the renderer; each time's frames written as they are drawn and kept for the sheet.
class FigureRenderer {
 public:
  FigureRenderer(const Args& args, const std::vector<TruthSample>& truth, const SyncLog& log,
                 GlBackend backend, int width, int height)
      : truth_(truth),
        syncs_(log.messages()),
        width_(width),
        height_(height),
        world_(load_world(args)),
        aspect_(static_cast<double>(width) / height),
        camera_(checked_camera(*world_, args.string_or("camera", default_camera(*world_)),
                               truth.front().pose, aspect_)),
        planner_(*world_),
        extrapolation_(make_predictor("extrapolation", *world_, planner_)),
        pss_(make_predictor("pss", *world_, planner_)),
        renderer_(backend) {}

  // the poses at time t and the three frames, written as STEM-true.png, ..; its entry of
  // frames.json
  nlohmann::ordered_json render(double t, const std::string& stem) {
    replay_until(t);
    const std::optional<Pose2> poses[3] = {truth_at(truth_, t).pose, predicted(*extrapolation_, t),
                                           predicted(*pss_, t)};
    nlohmann::ordered_json entry = {{"t", t}, {"poses", nlohmann::ordered_json::object()}};
    for (std::size_t r = 0; r < std::size(kRows); ++r) {
      entry["poses"][kRows[r].key] = pose_json(poses[r]);
      Image image = render_row(kRows[r], poses[r], *poses[0]);
      write_png(stem + "-" + kRows[r].key + ".png", image);
      images_.push_back(std::move(image));
    }
    return entry;
  }

  // row r, column i is images()[i * 3 + r]
  const std::vector<Image>& images() const { return images_; }

 private:
  // the predictors fed every sync stamped up to t (times only increase)
  void replay_until(double t) {
    while (next_ < syncs_.size() && syncs_[next_].stamp <= t) {
      extrapolation_->sync(syncs_[next_]);
      pss_->sync(syncs_[next_]);
      ++next_;
    }
  }

  static std::optional<Pose2> predicted(Predictor& p, double t) {
    if (!p.synced()) return std::nullopt;
    return p.predict(t).pose;
  }

  // a robot not predicted yet is not drawn; the camera then follows the true robot
  Image render_row(const Row& row, const std::optional<Pose2>& pose, const Pose2& truth) {
    Scene scene;
    if (pose) scene.robots.push_back({*pose, row.tint, false, row.key});
    const Camera cam = make_camera(*world_, camera_, pose.value_or(truth), aspect_);
    Image image = renderer_.render(*world_, scene, cam, width_, height_);
    if (!pose) {
      const int scale = width_ >= 200 ? 2 : 1;
      draw_text(image, 4 * scale, 4 * scale, "no sync yet", {200, 30, 30}, scale);
    }
    return image;
  }

  const std::vector<TruthSample>& truth_;
  const std::vector<SyncMessage>& syncs_;
  const int width_, height_;
  const std::unique_ptr<World> world_;
  const double aspect_;
  const std::string camera_;
  const ValueIterationPlanner planner_;
  const std::unique_ptr<Predictor> extrapolation_, pss_;
  Renderer renderer_;
  std::size_t next_ = 0;  // the next sync to replay
  std::vector<Image> images_;
};

// the contact sheet: a row per kRows, a column per time
void write_sheet(const std::filesystem::path& out, const std::vector<double>& times,
                 const std::vector<Image>& images) {
  std::vector<std::string> row_labels, column_labels;
  for (const Row& r : kRows) row_labels.push_back(r.label);
  for (const double t : times) column_labels.push_back(column_label(t));
  std::vector<const Image*> cells;
  for (std::size_t r = 0; r < std::size(kRows); ++r)
    for (std::size_t i = 0; i < times.size(); ++i)
      cells.push_back(&images[i * std::size(kRows) + r]);
  write_png(out / "sheet.png", compose_contact_sheet(row_labels, column_labels, cells));
}

void write_frames_json(const std::filesystem::path& out, const nlohmann::ordered_json& frames) {
  std::ofstream json(out / "frames.json");
  json << frames.dump(2) << "\n";
  if (!json) throw Error("--out: cannot write '" + (out / "frames.json").string() + "'");
}

}  // namespace

int run_frames(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"truth", "T.jsonl", "the robot's true states: lines {\"t\",\"x\",\"y\",\"theta\",..}"},
      {"syncs", "S.jsonl", "sync log: one sync message (JSON) a line, in arrival order"},
      {"from", "T0", "the first time (default: the truth's first)"},
      {"to", "T1", "the last time, included when it lands on the step (default: the truth's last)"},
      {"every", "S", "seconds between frames, > 0 (default 2)"},
      {"camera", "NAME",
       "a named camera of the world, follow, top or onboard (default: the world's first camera, "
       "else follow); follow and onboard track each image's own robot"},
      {"width", "N", "frame width in pixels, 1..4096 (default 320)"},
      {"height", "N", "frame height in pixels, 1..4096 (default 240)"},
      {"gl", "osmesa|egl", "OpenGL backend (default: $PSS_GL, else osmesa)"},
      {"out", "DIR", "the directory to write the frames, sheet.png and frames.json into"},
  };
  prepend_world_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "frames",
        "--world W --truth T.jsonl --syncs S.jsonl [--from T0] [--to T1] [--every 2] "
        "[--camera C] [--width 320 --height 240] [--gl osmesa|egl] --out DIR",
        "Renders the paper's Figure 8: at each time T0, T0 + every, .. up to T1 the true robot\n"
        "and the extrapolated and PSS predictions (a prediction at t knows the syncs stamped\n"
        "<= t, as in pss predict), as DIR/NNNN-true.png, DIR/NNNN-extrapolation.png and\n"
        "DIR/NNNN-pss.png (NNNN the time's index), the contact sheet DIR/sheet.png and\n"
        "DIR/frames.json: [{\"t\",\"poses\":{\"true\",\"extrapolation\",\"pss\"}},..]. Before the\n"
        "first sync a prediction's pose is null and its image shows no robot. Prints\n"
        "{\"frames\":N,\"out\":DIR}.",
        specs);
    return 0;
  }

  // the cheap arguments, then the logs, all before the world or GL
  const double every = args.number_or("every", 2.0);
  if (!(every > 0.0)) throw Error("--every: must be positive, got " + args.string("every"));
  const int width = static_cast<int>(args.integer_or("width", 320, 1, kMaxImageSize));
  const int height = static_cast<int>(args.integer_or("height", 240, 1, kMaxImageSize));
  const GlBackend backend =
      args.has("gl") ? parse_gl_backend(args.string("gl")) : gl_backend_from_env(GlBackend::osmesa);
  const std::filesystem::path out = args.string("out");
  args.string("world");  // required: checked before the slow work

  const std::vector<TruthSample> truth = read_truth_log(args.string("truth"));
  const std::vector<double> times = times_of(args, truth, every);
  check_sheet_size(times.size(), width, height);

  const std::string syncs_path = args.string("syncs");
  const SyncLog log =
      single_robot_log(read_sync_log(std::filesystem::path(syncs_path)), syncs_path);
  if (log.dropped() > 0)
    std::cerr << "pss frames: dropped " << log.dropped()
              << " syncs not newer than the one before\n";
  make_directory(out);

  // each time: the poses, the three frames; the images are kept for the sheet
  FigureRenderer figure(args, truth, log, backend, width, height);
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < times.size(); ++i)
    frames.push_back(figure.render(times[i], (out / frame_index(i)).string()));
  write_sheet(out, times, figure.images());
  write_frames_json(out, frames);

  std::cout << nlohmann::ordered_json{{"frames", times.size()}, {"out", out.string()}}.dump()
            << "\n";
  return 0;
}

}  // namespace pss::cli
