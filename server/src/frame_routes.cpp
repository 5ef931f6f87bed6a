// The image routes: frames, streams, their web_video_server aliases and the plan (see
// frame_routes.hpp).
#include "pss/server/frame_routes.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "format.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/sensor_overlays.hpp"
#include "pss/predictor/world.hpp"
#include "pss/renderer/camera.hpp"
#include "pss/renderer/jpeg.hpp"
#include "pss/server/query.hpp"
#include "pss/server/render_pool.hpp"
#include "pss/server/service.hpp"

// after Eigen (see http_server.cpp)
#include <httplib.h>

namespace pss {

namespace {

constexpr const char* kBoundary = "pssframe";

// what is drawn over the world
struct Overlays {
  bool goal = true, path = false, target = false, laser = false, sonar = false;

  static Overlays parse(const std::string& text) {
    Overlays o;
    o.goal = false;
    std::stringstream list(text);
    for (std::string name; std::getline(list, name, ',');) {
      if (name == "goal")
        o.goal = true;
      else if (name == "path")
        o.path = true;
      else if (name == "target")
        o.target = true;
      else if (name == "laser")
        o.laser = true;
      else if (name == "sonar")
        o.sonar = true;
      else if (!name.empty())
        throw ServiceError(400,
                           "overlays: expected a comma list of goal, path, target, laser, "
                           "sonar, got '" +
                               name.substr(0, 32) + "'");
    }
    return o;
  }
  std::string key() const {
    return std::string(goal ? "g" : "") + (path ? "p" : "") + (target ? "t" : "") +
           (laser ? "l" : "") + (sonar ? "s" : "");
  }
};

}  // namespace

struct FrameRoutes::Params {
  std::string camera;
  int width = 640, height = 480;
  std::string predictor = "pss";  // pss, extrapolation or both
  std::optional<double> t;
  Overlays overlays;
  int quality = kDefaultJpegQuality;
  double fps = 10.0;

  bool pss() const { return predictor != "extrapolation"; }
  bool extrapolation() const { return predictor != "pss"; }
  // what makes two frames of one prediction the same image
  std::string key(FrameFormat format) const {
    return camera + "|" + std::to_string(width) + "x" + std::to_string(height) + "|" + predictor +
           "|" + overlays.key() + "|" +
           (format == FrameFormat::png ? std::string("png") : "jpeg" + std::to_string(quality));
  }
};

namespace {

// the scene of one prediction: the predicted robot, the other predictor as a ghost, overlays
FrameJob frame_job(const Prediction& p, const FrameRoutes::Params& q, const World& world,
                   const ValueIterationPlanner& planner, FrameFormat format, bool cache);

}  // namespace

FrameRoutes::FrameRoutes(Service& service, RenderPool* pool, const HttpOptions& options)
    : service_(service),
      pool_(pool),
      options_(options),
      streams_(StreamHubOptions{options.max_streams, 30.0}) {}

FrameRoutes::~FrameRoutes() = default;

void FrameRoutes::stop() {
  streams_.stop();
}

FrameRoutes::Params FrameRoutes::parse(const httplib::Request& req, bool stream) const {
  const World& world = service_.world();
  const Query query(req.params);
  Params q;
  q.width =
      static_cast<int>(query.integer("width", 640, static_cast<std::size_t>(options_.max_width)));
  q.height =
      static_cast<int>(query.integer("height", 480, static_cast<std::size_t>(options_.max_height)));
  q.predictor = query.predictor(true);
  q.camera = query.text("camera", default_camera(world));
  const auto names = camera_names(world);
  if (std::find(names.begin(), names.end(), q.camera) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw ServiceError(400,
                       "camera: no camera '" + q.camera.substr(0, 64) + "' (known: " + known + ")");
  }
  if (query.has("t")) {
    if (stream)
      throw ServiceError(400,
                         "t: a stream shows the server's now; t is for frame.png and "
                         "frame.jpg");
    q.t = query.number("t");
  }
  if (query.has("overlays")) q.overlays = Overlays::parse(query.text("overlays"));
  q.quality = static_cast<int>(query.integer("quality", kDefaultJpegQuality, 100));
  if (const auto fps = query.number("fps")) q.fps = *fps;
  return q;
}

void FrameRoutes::png(const std::string& robot, const httplib::Request& req,
                      httplib::Response& res) {
  frame(robot, req, res, FrameFormat::png);
}

void FrameRoutes::jpeg(const std::string& robot, const httplib::Request& req,
                       httplib::Response& res) {
  frame(robot, req, res, FrameFormat::jpeg);
}

void FrameRoutes::frame(const std::string& robot, const httplib::Request& req,
                        httplib::Response& res, FrameFormat format) {
  const Params q = parse(req, false);
  const Prediction p =
      service_.predict(robot, q.t, q.pss(), q.extrapolation(), options_.frame_quantum);
  if (pool_ == nullptr) throw ServiceError(503, "rendering is off in this server");

  // the same prediction, view and format: the same ETag (and a 304 for a client that has it). The
  // ETag names the newest sync by its stamp, not by this server's count of syncs, so every
  // replica of a cluster gives a frame the same one (a robot's stamps increase in the stream)
  const std::string view =
      format_exact(p.sync.stamp) + "|" + format_exact(p.t) + "|" + q.key(format);
  const std::string key = p.robot + "|" + std::to_string(p.generation) + "|" + view;
  char etag[32];
  std::snprintf(etag, sizeof etag, "\"%016zx\"", std::hash<std::string>{}(p.robot + "|" + view));
  res.set_header("ETag", etag);
  // an explicit t is the same picture for everyone until the robot's next sync: shared caches
  // may serve it for a while; "now" moves on with the clock
  if (q.t && options_.frame_max_age > 0)
    res.set_header("Cache-Control", "public, max-age=" + std::to_string(options_.frame_max_age));
  else
    res.set_header("Cache-Control", "no-cache");
  res.set_header("X-PSS-Time", format_exact(p.t));
  if (req.get_header_value("If-None-Match") == etag) {
    res.status = 304;
    return;
  }
  // drawn by the pool, queued as this client's
  auto frame = pool_->frame(
      key, [&] { return frame_job(p, q, service_.world(), service_.planner(), format, true); },
      req.remote_addr);
  if (frame.wait_for(std::chrono::duration<double>(options_.frame_timeout)) !=
      std::future_status::ready)
    throw ServiceError(503, "the frame took too long");
  // written straight from the cached buffer (no copy per response)
  const FramePtr bytes = frame.get();
  res.set_content_provider(
      bytes->size(), format == FrameFormat::png ? "image/png" : "image/jpeg",
      [bytes](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        return sink.write(reinterpret_cast<const char*>(bytes->data()) + offset, length);
      });
}

void FrameRoutes::mjpeg(const std::string& robot, const httplib::Request& req,
                        httplib::Response& res) {
  const Params q = parse(req, true);
  // an unknown robot is a 404 now, not an empty stream
  service_.predict(robot, std::nullopt, false, true);
  if (pool_ == nullptr) throw ServiceError(503, "rendering is off in this server");

  // a channel's frame: the robot at the server's now, rendered by a worker (queued as the
  // channel's: each channel is a client of the render queue), never cached
  const std::string channel = robot + "|" + q.key(FrameFormat::jpeg);
  StreamRenderer render = [this, robot, q, channel]() -> StreamFrame {
    const Prediction p = service_.predict(robot, std::nullopt, q.pss(), q.extrapolation());
    const std::string key = "stream|" + p.robot + "|" + std::to_string(p.generation) + "|" +
                            format_exact(p.t) + "|" + q.key(FrameFormat::jpeg);
    auto frame = pool_->frame(
        key,
        [&] {
          return frame_job(p, q, service_.world(), service_.planner(), FrameFormat::jpeg, false);
        },
        "stream " + channel);
    if (frame.wait_for(std::chrono::duration<double>(options_.frame_timeout)) !=
        std::future_status::ready)
      throw ServiceError(503, "the frame took too long");
    return StreamFrame{frame.get(), p.t, 0};
  };
  std::shared_ptr<StreamHub::Stream> stream = streams_.open(channel, q.fps, std::move(render));

  // each part: its own headers (X-Timestamp: the robot time shown, as web_video_server sends)
  res.set_header("Cache-Control", "no-cache, no-store, must-revalidate");
  res.set_header("Pragma", "no-cache");
  res.set_chunked_content_provider(
      std::string("multipart/x-mixed-replace; boundary=") + kBoundary,
      [stream](std::size_t, httplib::DataSink& sink) {
        const std::optional<StreamFrame> f = stream->next();
        if (!f) {
          sink.done();
          return true;
        }
        const std::string head =
            std::string("--") + kBoundary +
            "\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(f->bytes->size()) +
            "\r\nX-Timestamp: " + format_exact(f->t) + "\r\n\r\n";
        return sink.write(head.data(), head.size()) &&
               sink.write(reinterpret_cast<const char*>(f->bytes->data()), f->bytes->size()) &&
               sink.write("\r\n", 2);
      });
}

void FrameRoutes::plan(const httplib::Request& req, httplib::Response& res) {
  const World& world = service_.world();
  const Query query(req.params);
  const auto width =
      static_cast<int>(query.integer("width", 640, static_cast<std::size_t>(options_.max_width)));
  const auto height =
      static_cast<int>(query.integer("height", 480, static_cast<std::size_t>(options_.max_height)));
  if (pool_ == nullptr) throw ServiceError(503, "rendering is off in this server");

  // the world rectangle the top camera shows: its clip-space corners taken back to the floor
  const Camera top = make_camera(world, "top", Pose2{}, static_cast<double>(width) / height);
  const Eigen::Matrix4f to_world = (top.projection * top.view).inverse();
  const Eigen::Vector4f lo = to_world * Eigen::Vector4f(-1, -1, 0, 1);
  const Eigen::Vector4f hi = to_world * Eigen::Vector4f(1, 1, 0, 1);
  char bounds[160];
  std::snprintf(bounds, sizeof bounds, "%.6f,%.6f,%.6f,%.6f", lo.x() / lo.w(), lo.y() / lo.w(),
                hi.x() / hi.w(), hi.y() / hi.w());
  res.set_header("X-PSS-Bounds", bounds);
  res.set_header("Cache-Control", "max-age=3600");

  const std::string key = "plan|" + std::to_string(width) + "x" + std::to_string(height);
  auto frame = pool_->frame(
      key,
      [&] {
        FrameJob job;
        job.camera = "top";
        job.width = width;
        job.height = height;
        return job;
      },
      req.remote_addr);
  if (frame.wait_for(std::chrono::duration<double>(options_.frame_timeout)) !=
      std::future_status::ready)
    throw ServiceError(503, "the frame took too long");
  const FramePtr bytes = frame.get();
  res.set_content(reinterpret_cast<const char*>(bytes->data()), bytes->size(), "image/png");
}

namespace {

std::string topic_robot(const httplib::Request& req) {
  std::string topic = Query(req.params).text("topic");
  if (!topic.empty() && topic.front() == '/') topic.erase(0, 1);
  if (topic.empty()) throw ServiceError(400, "topic: expected the robot id (?topic=ID)");
  return topic;
}

FrameJob frame_job(const Prediction& p, const FrameRoutes::Params& q, const World& world,
                   const ValueIterationPlanner& planner, FrameFormat format, bool cache) {
  FrameJob job;
  job.camera = q.camera;
  job.width = q.width;
  job.height = q.height;
  job.format = format;
  job.quality = q.quality;
  job.cache = cache;
  // the predicted robot; with both predictors the extrapolation as a ghost beside it
  const Eigen::Vector4f own_colours(1, 1, 1, 0);
  if (p.pss) job.scene.robots.push_back({p.pss->pose, own_colours, false, "pss"});
  if (p.extrapolation && p.pss)
    job.scene.robots.push_back(ghost_robot(p.extrapolation->pose, 1, "extrapolation"));
  else if (p.extrapolation)
    job.scene.robots.push_back({p.extrapolation->pose, own_colours, false, "extrapolation"});
  // overlays of the robot the camera follows
  const Pose2 focus = p.pss ? p.pss->pose : p.extrapolation->pose;
  SceneOverlays& o = job.scene.overlays;
  if (q.overlays.goal) o.goal = p.sync.goal;
  if (p.sync.goal && (q.overlays.path || q.overlays.target)) {
    const Eigen::Vector2d from(focus.x, focus.y);
    try {
      const auto vf = planner.value_function(*p.sync.goal, from);
      if (q.overlays.path) o.path = planner.plan(*vf, from, *p.sync.goal).path;
      if (q.overlays.target) o.target = planner.target(*vf, from);
    } catch (const Error&) {
      // a goal the planner cannot take has no path to draw
    }
  }
  add_sensor_overlays(world, focus, o, {q.overlays.laser, q.overlays.sonar});
  return job;
}

}  // namespace

void FrameRoutes::snapshot(const httplib::Request& req, httplib::Response& res) {
  jpeg(topic_robot(req), req, res);
}

void FrameRoutes::stream(const httplib::Request& req, httplib::Response& res) {
  const std::string robot = topic_robot(req);
  const std::string type = Query(req.params).text("type", "mjpeg");
  if (type != "mjpeg")
    throw ServiceError(400,
                       "type: only mjpeg streams are served, got '" + type.substr(0, 32) + "'");
  mjpeg(robot, req, res);
}

}  // namespace pss
