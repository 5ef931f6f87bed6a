// The HTTP API of DESIGN.md on cpp-httplib: sync intake, robots, state, syncs, frames and
// streams (frame_routes.hpp), cameras, the embedded browser viewer, /healthz and /metrics. Every
// handler catches everything at its boundary: a ServiceError answers its status, any other failure
// 500, always as
// {"error": "..."}; cpp-httplib's own errors (404, 413, ...) get the same JSON body.
//
// Limits: bodies over 64 KiB answer 413, a sync without Content-Type application/json 415, a
// known path with the wrong method 405, frame sizes outside 1..1920 x 1..1080 400.
#pragma once

#include <memory>
#include <string>
#include <thread>

namespace httplib {
class Server;
}

namespace pss {

class Service;
class Metrics;
class RenderPool;
class FrameRoutes;
class StreamHub;

struct HttpOptions {
  int threads = 64;                  // connection threads (keep-alive holds one each)
  std::size_t max_body = 64 * 1024;  // bytes
  int max_width = 1920, max_height = 1080;
  double frame_quantum = 0.05;   // s: frame times are rounded to this after the sync
  double frame_timeout = 30.0;   // s a request waits for its frame
  std::size_t max_streams = 32;  // MJPEG streams open at once; one more answers 503
};

class HttpServer {
 public:
  // `pool` may be null: frame.png then answers 503. All must outlive the server.
  HttpServer(Service& service, Metrics& metrics, RenderPool* pool, HttpOptions options = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds host:port (port 0: any free port) and returns the port; throws pss::Error.
  int bind(const std::string& host, int port);
  // Serves on a background thread until stop().
  void start();
  void stop();

  // the metrics label of a request path: its route pattern, or "other"
  static std::string route_of(const std::string& path);
  // the MJPEG streams (stream.mjpeg and /stream)
  const StreamHub& streams() const;

 private:
  void install();

  Service& service_;
  Metrics& metrics_;
  RenderPool* pool_;
  HttpOptions options_;
  std::unique_ptr<FrameRoutes> frames_;  // frame.png, frame.jpg, stream.mjpeg, plan.png
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
};

}  // namespace pss
