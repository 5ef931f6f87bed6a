// The HTTP API of DESIGN.md: sync intake, robots, state, syncs, frames and streams
// (frame_routes.hpp), cameras, the embedded browser viewer, /healthz and /metrics. The routes are
// one table (http_server.cpp) that reads as the API; requests are parsed and routed by cpp-httplib
// and read off the network by Connections (connections.hpp: slow or idle clients hold no thread).
// Every handler catches everything at its boundary: a ServiceError answers its status, any other
// failure 500, always as {"error": "..."}; cpp-httplib's own errors (404, 413, ...) get the same
// JSON body.
//
// Limits: bodies over 64 KiB answer 413, a sync without Content-Type application/json 415, a
// known path with the wrong method 405, frame sizes outside 1..1920 x 1..1080 400, syncs?limit=
// outside 1..100000 400; see ConnectionOptions for the connection limits and read timeouts.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pss/server/connection_options.hpp"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace pss {

class Service;
class Metrics;
class RenderPool;
class Connections;
class FrameRoutes;
class StreamHub;

struct HttpOptions {
  ConnectionOptions connections;
  int max_width = 1920, max_height = 1080;
  double frame_quantum = 0.05;  // s: frame times are rounded to this after the sync
  double frame_timeout = 30.0;  // s a request waits for its frame
  // s a frame with an explicit t may be served again by caches (nginx proxy_cache, a CDN): the
  // next sync changes it, so no longer than a sync period
  int frame_max_age = 1;
  std::size_t max_streams = 32;     // MJPEG streams open at once; one more answers 503
  std::size_t syncs_limit = 10000;  // syncs?limit= default
  std::size_t syncs_max = 100000;   // and its largest value
};

// What a route's handler works with.
struct HttpContext {
  Service& service;
  Metrics& metrics;
  RenderPool* pool;  // null: frames answer 503
  FrameRoutes& frames;
  const HttpOptions& options;
};

// One route of the API: method, the path pattern cpp-httplib matches (a regex over the decoded
// path), the name metrics and 405 answers use, and the handler.
struct Route {
  const char* method;
  const char* pattern;
  const char* name;
  void (*handler)(const HttpContext&, const httplib::Request&, httplib::Response&);
};

class HttpServer {
 public:
  // `pool` may be null: frames and streams then answer 503. All must outlive the server.
  HttpServer(Service& service, Metrics& metrics, RenderPool* pool, HttpOptions options = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds host:port (port 0: any free port) and returns the port; throws pss::Error.
  int bind(const std::string& host, int port);
  // Serves on background threads until stop().
  void start();
  void stop();

  // the MJPEG streams (stream.mjpeg and /stream)
  const StreamHub& streams() const;

  // the routes, in the order they are matched
  static const std::vector<Route>& routes();
  // the metrics label of a request path: its route's name, or "other"
  static std::string route_of(const std::string& path);

 private:
  class Router;
  void install();

  HttpOptions options_;
  std::unique_ptr<FrameRoutes> frames_;  // frame.png, frame.jpg, stream.mjpeg, plan.png
  HttpContext context_;
  std::unique_ptr<Router> router_;
  std::unique_ptr<Connections> connections_;
};

}  // namespace pss
