// The HTTP API (see http_server.hpp).
#include "pss/server/http_server.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>

#include "pss/predictor/world.hpp"
#include "pss/renderer/camera.hpp"
#include "pss/server/frame_routes.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/render_pool.hpp"
#include "pss/server/service.hpp"
#include "pss/server/viewer_assets.hpp"

// after Eigen: <resolv.h>, which cpp-httplib includes, defines a macro _res that Eigen uses as a
// name
#include <httplib.h>

namespace pss {

namespace {

using Clock = std::chrono::steady_clock;

// when the request being handled on this thread arrived (set before routing)
thread_local Clock::time_point request_start{};

std::string error_json(const std::string& message) {
  return nlohmann::json{{"error", message}}.dump();
}

void fail(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  if (status == 503) res.set_header("Retry-After", "1");
  res.set_content(error_json(message), "application/json");
}

std::optional<double> number_param(const httplib::Request& req, const char* name) {
  if (!req.has_param(name)) return std::nullopt;
  return parse_query_number(req.get_param_value(name), name);
}

std::string predictor_param(const httplib::Request& req, bool allow_both) {
  const std::string p = req.has_param("predictor") ? req.get_param_value("predictor") : "pss";
  if (p == "pss" || p == "extrapolation" || (allow_both && p == "both")) return p;
  if (p == "both")
    throw ServiceError(400,
                       "predictor: state answers one predictor (pss or extrapolation); both is "
                       "for frame.png");
  throw ServiceError(400, "predictor: expected pss, extrapolation" +
                              std::string(allow_both ? " or both" : "") + ", got '" +
                              p.substr(0, 32) + "'");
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
  nlohmann::ordered_json j = prediction_json(s, predictor);
  j["robot"] = p.robot;
  j["stamp"] = p.sync.stamp;
  if (p.sync.seq) j["seq"] = *p.sync.seq;
  if (p.clamped) {
    j["clamped"] = true;
    j["requested_t"] = p.requested_t;
  }
  return j;
}

}  // namespace

HttpServer::HttpServer(Service& service, Metrics& metrics, RenderPool* pool, HttpOptions options)
    : service_(service),
      metrics_(metrics),
      pool_(pool),
      options_(options),
      frames_(std::make_unique<FrameRoutes>(service, pool, options)),
      server_(std::make_unique<httplib::Server>()) {
  metrics_.set_stream_metrics([this] { return frames_->streams().prometheus(); });
  install();
}

HttpServer::~HttpServer() {
  stop();
  metrics_.set_stream_metrics(nullptr);
}

std::string HttpServer::route_of(const std::string& path) {
  static const std::string robots = "/api/v1/robots";
  if (path == robots || path == robots + "/") return robots;
  if (path.rfind(robots + "/", 0) == 0) {
    const auto rest = path.substr(robots.size() + 1);
    const auto slash = rest.find('/');
    if (slash != std::string::npos) {
      const auto tail = rest.substr(slash + 1);
      if (tail == "sync" || tail == "state" || tail == "syncs" || tail == "frame.png" ||
          tail == "frame.jpg" || tail == "stream.mjpeg")
        return robots + "/{id}/" + tail;
    }
    return "other";
  }
  if (path == "/api/v1/cameras" || path == "/healthz" || path == "/metrics") return path;
  if (path == "/api/v1/plan.png" || path == "/stream" || path == "/snapshot") return path;
  if (viewer_asset(path) != nullptr) return "/";
  return "other";
}

void HttpServer::install() {
  auto& s = *server_;
  s.new_task_queue = [n = options_.threads] { return new httplib::ThreadPool(n); };
  s.set_payload_max_length(options_.max_body);
  s.set_keep_alive_max_count(100000);
  s.set_tcp_nodelay(true);  // small JSON answers go out at once, not after a delayed ACK
  s.set_read_timeout(10, 0);
  s.set_write_timeout(10, 0);

  s.set_pre_routing_handler([](const httplib::Request&, httplib::Response&) {
    request_start = Clock::now();
    return httplib::Server::HandlerResponse::Unhandled;
  });
  s.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    const double seconds =
        request_start == Clock::time_point{}
            ? 0.0
            : std::chrono::duration<double>(Clock::now() - request_start).count();
    request_start = Clock::time_point{};
    metrics_.record_request(route_of(req.path), res.status, seconds);
  });
  // cpp-httplib's own answers (404, 413, ...) and any handler's error without a body
  s.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request&, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        res.set_content(error_json(status_message(res.status)), "application/json");
        return httplib::Server::HandlerResponse::Handled;
      }));
  s.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          fail(res, 500, std::string("internal error: ") + e.what());
        } catch (...) {
          fail(res, 500, "internal error");
        }
      });

  // every handler's boundary: expected failures answer their status, anything else 500
  using Body = std::function<void(const httplib::Request&, httplib::Response&)>;
  const auto guarded = [](Body body) {
    return [body = std::move(body)](const httplib::Request& req, httplib::Response& res) {
      try {
        body(req, res);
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
  };

  s.Post(R"(/api/v1/robots/([^/]+)/sync)", guarded([this](const auto& req, auto& res) {
           const std::string id = req.matches[1].str();
           if (!valid_robot_id(id))
             throw ServiceError(
                 400, "robot id '" + id.substr(0, 80) + "' does not match [A-Za-z0-9_-]{1,64}");
           std::optional<std::string> token;
           const std::string auth = req.get_header_value("Authorization");
           if (auth.rfind("Bearer ", 0) == 0) token = auth.substr(7);
           if (service_.requires_token() && !token)
             throw ServiceError(401, "this server needs a sync token (Authorization: Bearer ..)");
           const std::string type = req.get_header_value("Content-Type");
           const std::string media = type.substr(0, type.find(';'));
           if (media != "application/json")
             throw ServiceError(
                 415, "Content-Type: expected application/json, got '" + type.substr(0, 64) + "'");
           const SyncResult r = service_.submit_sync(id, req.body, token, "http");
           nlohmann::ordered_json j = {{"accepted", r.accepted},
                                       {"reason", r.reason},
                                       {"robot", r.message.robot},
                                       {"stamp", r.message.stamp},
                                       {"newest_stamp", r.newest_stamp}};
           res.set_content(j.dump(), "application/json");
         }));

  s.Get(R"(/api/v1/robots/?)", guarded([this](const auto&, auto& res) {
          res.set_content(service_.robots_json(), "application/json");
        }));

  s.Get(R"(/api/v1/robots/([^/]+)/state)", guarded([this](const auto& req, auto& res) {
          const std::string predictor = predictor_param(req, false);
          const Prediction p = service_.predict(req.matches[1].str(), number_param(req, "t"),
                                                predictor == "pss", predictor == "extrapolation");
          const auto& state = predictor == "pss" ? *p.pss : *p.extrapolation;
          res.set_content(state_json(p, state, predictor).dump(), "application/json");
        }));

  s.Get(R"(/api/v1/robots/([^/]+)/syncs)", guarded([this](const auto& req, auto& res) {
          res.set_content(service_.syncs_jsonl(req.matches[1].str(), number_param(req, "from"),
                                               number_param(req, "to")),
                          "application/x-ndjson");
        }));

  // frames and streams (frame_routes.cpp), with the ROS web_video_server aliases
  const auto frames = [this](auto route) {
    return [this, route](const httplib::Request& req, httplib::Response& res) {
      (frames_.get()->*route)(req.matches[1].str(), req, res);
    };
  };
  s.Get(R"(/api/v1/robots/([^/]+)/frame\.png)", guarded(frames(&FrameRoutes::png)));
  s.Get(R"(/api/v1/robots/([^/]+)/frame\.jpg)", guarded(frames(&FrameRoutes::jpeg)));
  s.Get(R"(/api/v1/robots/([^/]+)/stream\.mjpeg)", guarded(frames(&FrameRoutes::mjpeg)));
  s.Get("/api/v1/plan.png",
        guarded([this](const auto& req, auto& res) { frames_->plan(req, res); }));
  s.Get("/snapshot", guarded([this](const auto& req, auto& res) { frames_->snapshot(req, res); }));
  s.Get("/stream", guarded([this](const auto& req, auto& res) { frames_->stream(req, res); }));

  s.Get("/api/v1/cameras", guarded([this](const auto&, auto& res) {
          const World& world = service_.world();
          nlohmann::ordered_json cams = nlohmann::ordered_json::array();
          for (const auto& c : world.cameras())
            cams.push_back({{"name", c.name},
                            {"builtin", false},
                            {"position", {c.position.x(), c.position.y(), c.position.z()}},
                            {"look_at", {c.look_at.x(), c.look_at.y(), c.look_at.z()}},
                            {"fov_y", c.fov_y}});
          for (const auto& name : builtin_cameras())
            cams.push_back({{"name", name}, {"builtin", true}});
          res.set_content(
              nlohmann::ordered_json{{"cameras", cams}, {"default", default_camera(world)}}.dump(),
              "application/json");
        }));

  s.Get("/healthz", guarded([this](const auto&, auto& res) {
          const auto area = service_.world().area();
          res.set_content(
              nlohmann::ordered_json{
                  {"status", "ok"},
                  {"robots", service_.robot_ids().size()},
                  {"world", service_.world().name()},
                  {"area", {area.min().x(), area.min().y(), area.max().x(), area.max().y()}}}
                  .dump(),
              "application/json");
        }));

  s.Get("/metrics", guarded([this](const auto&, auto& res) {
          res.set_content(metrics_.prometheus(), "text/plain; version=0.0.4");
        }));

  s.Get(R"(/|/[A-Za-z0-9_.-]+)", guarded([](const auto& req, auto& res) {
          const ViewerAsset* asset = viewer_asset(req.path);
          if (asset == nullptr) throw ServiceError(404, "not found");
          res.set_content(std::string(asset->body), std::string(asset->content_type).c_str());
        }));

  // a known path with the wrong method: 405 with the methods it takes; anything else 404
  const auto other = guarded([](const auto& req, auto& res) {
    const std::string route = route_of(req.path);
    if (route == "other") throw ServiceError(404, "not found");
    res.set_header("Allow", route.ends_with("/sync") ? "POST" : "GET");
    throw ServiceError(405, req.method + " is not allowed on " + route);
  });
  s.Get(".*", other);
  s.Post(".*", other);
  s.Put(".*", other);
  s.Delete(".*", other);
  s.Patch(".*", other);
  s.Options(".*", other);
}

const StreamHub& HttpServer::streams() const {
  return frames_->streams();
}

int HttpServer::bind(const std::string& host, int port) {
  const int bound = port == 0 ? server_->bind_to_any_port(host.c_str())
                              : (server_->bind_to_port(host.c_str(), port) ? port : -1);
  if (bound <= 0)
    throw Error("--bind/--port: cannot listen on " + host + ":" + std::to_string(port));
  return bound;
}

void HttpServer::start() {
  thread_ = std::thread([this] { server_->listen_after_bind(); });
}

void HttpServer::stop() {
  if (frames_) frames_->stop();  // streams end first: no connection waits for its next tick
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace pss
