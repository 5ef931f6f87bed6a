// The HTTP API (see http_server.hpp).
#include "pss/server/http_server.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>

#include "connections.hpp"
#include "format.hpp"
#include "pss/predictor/world.hpp"
#include "pss/renderer/camera.hpp"
#include "pss/server/frame_routes.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/query.hpp"
#include "pss/server/render_pool.hpp"
#include "pss/server/service.hpp"
#include "pss/server/viewer_assets.hpp"

// after Eigen: <resolv.h>, which cpp-httplib includes, defines a macro _res that Eigen uses as a
// name
#include <httplib.h>

namespace pss {

namespace {

using Clock = std::chrono::steady_clock;
using Request = httplib::Request;
using Response = httplib::Response;

// the request being handled on this thread: when it arrived and the route that took it
thread_local Clock::time_point request_start{};
thread_local const char* request_route = nullptr;

std::string error_json(const std::string& message) {
  return nlohmann::json{{"error", message}}.dump();
}

void fail(Response& res, int status, const std::string& message) {
  res.status = status;
  if (status == 503) res.set_header("Retry-After", "1");
  res.set_content(error_json(message), "application/json");
}

const char* status_message(int status) {
  switch (status) {
    case 400:
      return "bad request";
    case 404:
      return "not found";
    case 405:
      return "method not allowed";
    case 413:
      return "request body larger than 64 KiB";
    case 414:
      return "request URI too long";
    case 415:
      return "unsupported media type";
    case 503:
      return "service unavailable";
    default:
      return status >= 500 ? "internal error" : "request failed";
  }
}

nlohmann::ordered_json state_json(const Prediction& p, const PredictedState& s,
                                  const std::string& predictor) {
  nlohmann::ordered_json j = prediction_json(s, predictor);  // tiny velocities flushed to 0
  j["robot"] = p.robot;
  j["stamp"] = p.sync.stamp;
  if (p.sync.seq) j["seq"] = *p.sync.seq;
  if (p.clamped) {
    j["clamped"] = true;
    j["requested_t"] = p.requested_t;
  }
  return j;
}

// ---------------------------------------------------------------------------------------------
// the handlers, one a route

// the robot id of a /robots/{id}/... route (any text, slashes too: see routes()); 400 unless it
// is one (DESIGN.md)
std::string robot_id(const Request& req) {
  std::string id = req.matches[1].str();
  if (!valid_robot_id(id))
    throw ServiceError(400,
                       "robot id '" + id.substr(0, 80) + "' does not match [A-Za-z0-9_-]{1,64}");
  return id;
}

void post_sync(const HttpContext& ctx, const Request& req, Response& res) {
  // who may send it, and how
  const std::string id = robot_id(req);
  std::optional<std::string> token;
  const std::string auth = req.get_header_value("Authorization");
  if (auth.rfind("Bearer ", 0) == 0) token = auth.substr(7);
  if (ctx.service.requires_token() && !token)
    throw ServiceError(401, "this server needs a sync token (Authorization: Bearer ..)");
  const std::string type = req.get_header_value("Content-Type");
  const std::string media = type.substr(0, type.find(';'));
  if (media != "application/json")
    throw ServiceError(415,
                       "Content-Type: expected application/json, got '" + type.substr(0, 64) + "'");
  // taken or dropped
  const SyncResult r = ctx.service.submit_sync(id, req.body, token, "http");
  nlohmann::ordered_json j = {{"accepted", r.accepted},
                              {"reason", r.reason},
                              {"robot", r.message.robot},
                              {"stamp", r.message.stamp},
                              {"newest_stamp", r.newest_stamp}};
  res.set_content(j.dump(), "application/json");
}

void get_robots(const HttpContext& ctx, const Request&, Response& res) {
  res.set_content(ctx.service.robots_json(), "application/json");
}

void get_state(const HttpContext& ctx, const Request& req, Response& res) {
  const Query q(req.params);
  const std::string predictor = q.predictor(false);
  // the spread is PSS's (extrapolation has none: asked for it, the reply has no "spread")
  const Prediction p = ctx.service.predict(robot_id(req), q.number("t"), predictor == "pss",
                                           predictor == "extrapolation", 0.0, q.flag("spread"));
  const auto& state = predictor == "pss" ? *p.pss : *p.extrapolation;
  res.set_content(state_json(p, state, predictor).dump(), "application/json");
}

void get_syncs(const HttpContext& ctx, const Request& req, Response& res) {
  // at most `limit` lines, streamed from the log; where to go on when cut short
  const Query q(req.params);
  const std::size_t limit = q.integer("limit", ctx.options.syncs_limit, ctx.options.syncs_max);
  std::shared_ptr<const SyncSlice> slice =
      ctx.service.syncs(robot_id(req), q.number("from"), q.number("to"), limit);
  if (slice->next_from()) res.set_header("X-PSS-Next-From", format_exact(*slice->next_from()));
  const auto size = static_cast<std::size_t>(slice->size());
  res.set_content_provider(
      size, "application/x-ndjson",
      [slice](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        std::string chunk;
        if (!slice->read(offset, std::min<std::size_t>(length, 64 * 1024), chunk)) return false;
        return sink.write(chunk.data(), chunk.size());
      });
}

// frames and streams (frame_routes.cpp), with the ROS web_video_server aliases
void get_frame_png(const HttpContext& ctx, const Request& req, Response& res) {
  ctx.frames.png(robot_id(req), req, res);
}

void get_frame_jpg(const HttpContext& ctx, const Request& req, Response& res) {
  ctx.frames.jpeg(robot_id(req), req, res);
}

void get_stream_mjpeg(const HttpContext& ctx, const Request& req, Response& res) {
  ctx.frames.mjpeg(robot_id(req), req, res);
}

void get_plan_png(const HttpContext& ctx, const Request& req, Response& res) {
  ctx.frames.plan(req, res);
}

void get_snapshot(const HttpContext& ctx, const Request& req, Response& res) {
  ctx.frames.snapshot(req, res);
}

void get_stream(const HttpContext& ctx, const Request& req, Response& res) {
  ctx.frames.stream(req, res);
}

void get_cameras(const HttpContext& ctx, const Request&, Response& res) {
  const World& world = ctx.service.world();
  nlohmann::ordered_json cams = nlohmann::ordered_json::array();
  for (const auto& c : world.cameras())
    cams.push_back({{"name", c.name},
                    {"builtin", false},
                    {"position", {c.position.x(), c.position.y(), c.position.z()}},
                    {"look_at", {c.look_at.x(), c.look_at.y(), c.look_at.z()}},
                    {"fov_y", c.fov_y}});
  for (const auto& name : builtin_cameras()) cams.push_back({{"name", name}, {"builtin", true}});
  res.set_content(
      nlohmann::ordered_json{{"cameras", cams}, {"default", default_camera(world)}}.dump(),
      "application/json");
}

void get_healthz(const HttpContext& ctx, const Request&, Response& res) {
  const auto area = ctx.service.world().area();
  res.set_content(
      nlohmann::ordered_json{
          {"status", "ok"},
          {"robots", ctx.service.robot_ids().size()},
          {"world", ctx.service.world().name()},
          {"area", {area.min().x(), area.min().y(), area.max().x(), area.max().y()}}}
          .dump(),
      "application/json");
}

void get_metrics(const HttpContext& ctx, const Request&, Response& res) {
  res.set_content(ctx.metrics.prometheus(), "text/plain; version=0.0.4");
}

void get_viewer(const HttpContext&, const Request& req, Response& res) {
  const ViewerAsset* asset = viewer_asset(req.path);
  if (asset == nullptr) throw ServiceError(404, "not found");
  res.set_content(std::string(asset->body), std::string(asset->content_type).c_str());
}

// the routes with their regexes compiled once, for route_of and 405 answers
struct CompiledRoute {
  const Route* route;
  std::regex pattern;
};
const std::vector<CompiledRoute>& compiled_routes() {
  static const std::vector<CompiledRoute> compiled = [] {
    std::vector<CompiledRoute> out;
    for (const Route& r : HttpServer::routes()) out.push_back({&r, std::regex(r.pattern)});
    return out;
  }();
  return compiled;
}

}  // namespace

// The API, as DESIGN.md's table has it. A robot id is whatever lies between /robots/ and the
// route's last part, slashes (a/b, a%2Fb decoded) and nothing included, so that an id outside
// [A-Za-z0-9_-]{1,64} reaches its route and is answered 400 there (robot_id), not 404.
const std::vector<Route>& HttpServer::routes() {
  static const std::vector<Route> table = {
      {"POST", R"(/api/v1/robots/(.*)/sync)", "/api/v1/robots/{id}/sync", post_sync},
      {"GET", R"(/api/v1/robots/?)", "/api/v1/robots", get_robots},
      {"GET", R"(/api/v1/robots/(.*)/state)", "/api/v1/robots/{id}/state", get_state},
      {"GET", R"(/api/v1/robots/(.*)/syncs)", "/api/v1/robots/{id}/syncs", get_syncs},
      {"GET", R"(/api/v1/robots/(.*)/frame\.png)", "/api/v1/robots/{id}/frame.png", get_frame_png},
      {"GET", R"(/api/v1/robots/(.*)/frame\.jpg)", "/api/v1/robots/{id}/frame.jpg", get_frame_jpg},
      {"GET", R"(/api/v1/robots/(.*)/stream\.mjpeg)", "/api/v1/robots/{id}/stream.mjpeg",
       get_stream_mjpeg},
      {"GET", R"(/api/v1/plan\.png)", "/api/v1/plan.png", get_plan_png},
      {"GET", "/snapshot", "/snapshot", get_snapshot},
      {"GET", "/stream", "/stream", get_stream},
      {"GET", "/api/v1/cameras", "/api/v1/cameras", get_cameras},
      {"GET", "/healthz", "/healthz", get_healthz},
      {"GET", "/metrics", "/metrics", get_metrics},
      {"GET", R"(/|/[A-Za-z0-9_.-]+)", "/", get_viewer},
  };
  return table;
}

std::string HttpServer::route_of(const std::string& path) {
  for (const auto& r : compiled_routes())
    if (std::regex_match(path, r.pattern)) return r.route->name;
  return "other";
}

// cpp-httplib's request processing, fed by Connections instead of its own sockets
class HttpServer::Router : public httplib::Server {
 public:
  bool serve(httplib::Stream& stream, bool close_connection, bool& connection_closed) {
    return process_request(stream, close_connection, connection_closed, nullptr);
  }
  // cpp-httplib writes an answer's streamed content only while it has a listening socket (and
  // stops at once when it has none: a stop cuts long answers short)
  void set_listening(int fd) { svr_sock_ = fd; }
};

HttpServer::HttpServer(Service& service, Metrics& metrics, RenderPool* pool, HttpOptions options)
    : options_(options),
      frames_(std::make_unique<FrameRoutes>(service, pool, options_)),
      context_{service, metrics, pool, *frames_, options_},
      router_(std::make_unique<Router>()),
      connections_(std::make_unique<Connections>(
          options_.connections,
          [this](httplib::Stream& s, bool close, bool& closed) {
            return router_->serve(s, close, closed);
          },
          metrics)) {
  context_.metrics.set_stream_metrics([this] { return frames_->streams().prometheus(); });
  install();
}

HttpServer::~HttpServer() {
  stop();
  context_.metrics.set_stream_metrics(nullptr);
}

const StreamHub& HttpServer::streams() const {
  return frames_->streams();
}

void HttpServer::install() {
  auto& s = *router_;
  s.set_payload_max_length(options_.connections.max_body_bytes);

  // timing and metrics: by the route that took the request, else by its path
  s.set_pre_routing_handler([](const Request&, Response&) {
    request_start = Clock::now();
    request_route = nullptr;
    return httplib::Server::HandlerResponse::Unhandled;
  });
  s.set_logger([this](const Request& req, const Response& res) {
    const double seconds =
        request_start == Clock::time_point{}
            ? 0.0
            : std::chrono::duration<double>(Clock::now() - request_start).count();
    request_start = Clock::time_point{};
    context_.metrics.record_request(request_route != nullptr ? request_route : route_of(req.path),
                                    res.status, seconds);
  });
  // cpp-httplib's own answers (404, 413, ...) and any handler's error without a body
  s.set_error_handler(httplib::Server::HandlerWithResponse([](const Request&, Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    res.set_content(error_json(status_message(res.status)), "application/json");
    return httplib::Server::HandlerResponse::Handled;
  }));
  s.set_exception_handler([](const Request&, Response& res, std::exception_ptr ep) {
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      fail(res, 500, std::string("internal error: ") + e.what());
    } catch (...) {
      fail(res, 500, "internal error");
    }
  });

  // every route, each handler guarded: expected failures answer their status, anything else 500
  for (const Route& r : routes()) {
    auto handler = [this, &r](const Request& req, Response& res) {
      request_route = r.name;
      try {
        r.handler(context_, req, res);
      } catch (const ServiceError& e) {
        fail(res, e.status(), e.what());
      } catch (const Error& e) {
        fail(res, 400, e.what());
      } catch (const std::exception& e) {
        fail(res, 500, std::string("internal error: ") + e.what());
      } catch (...) {
        fail(res, 500, "internal error");
      }
    };
    const std::string method = r.method;
    if (method == "GET")
      s.Get(r.pattern, handler);
    else if (method == "POST")
      s.Post(r.pattern, handler);
  }

  // a known path with the wrong method: 405 with the methods it takes; anything else 404
  const auto other = [](const Request& req, Response& res) {
    std::string allow;
    for (const auto& r : compiled_routes())
      if (std::regex_match(req.path, r.pattern))
        allow += (allow.empty() ? "" : ", ") + std::string(r.route->method);
    if (allow.empty()) return fail(res, 404, "not found");
    res.set_header("Allow", allow);
    fail(res, 405, req.method + " is not allowed on " + route_of(req.path));
  };
  s.Get(".*", other);
  s.Post(".*", other);
  s.Put(".*", other);
  s.Delete(".*", other);
  s.Patch(".*", other);
  s.Options(".*", other);
}

int HttpServer::bind(const std::string& host, int port) {
  return connections_->bind(host, port);
}

void HttpServer::start() {
  router_->set_listening(connections_->listening());
  connections_->start();
}

void HttpServer::stop() {
  if (frames_) frames_->stop();  // streams end first: no connection waits for its next tick
  if (router_) router_->set_listening(-1);
  if (connections_) connections_->stop();
}

}  // namespace pss
