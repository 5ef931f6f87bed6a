// The image routes of the HTTP API, which the route table in http_server.cpp hands over to:
// frame.png and frame.jpg (one frame of a robot), stream.mjpeg (DESIGN.md, "Streams": a
// multipart/x-mixed-replace stream of JPEG parts at the server's now, paced and shared through a
// StreamHub), the ROS web_video_server aliases /snapshot?topic=ID and /stream?topic=ID, and
// plan.png (the world from above without robots, with the rectangle it shows in X-PSS-Bounds,
// for the viewer's plan).
//
// Frame parameters: camera, width, height, predictor (pss, extrapolation or both), t (not for
// streams), overlays (a comma list of goal, path, target, laser, sonar; default goal; empty for
// none), quality (JPEG, 1..100, default 80), fps (streams, default 10, at most 30). Bad values
// answer ServiceError 400 naming the parameter.
#pragma once

#include <memory>
#include <string>

#include "pss/server/http_server.hpp"
#include "pss/server/stream_hub.hpp"

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace pss {

class Service;
class RenderPool;

class FrameRoutes {
 public:
  struct Params;  // the frame parameters of one request

  // `pool` may be null: every image route then answers 503. Both must outlive the routes.
  FrameRoutes(Service& service, RenderPool* pool, const HttpOptions& options);
  ~FrameRoutes();

  void png(const std::string& robot, const httplib::Request& req, httplib::Response& res);
  void jpeg(const std::string& robot, const httplib::Request& req, httplib::Response& res);
  void mjpeg(const std::string& robot, const httplib::Request& req, httplib::Response& res);
  void plan(const httplib::Request& req, httplib::Response& res);
  // web_video_server's URL shape: the robot id is the topic (a leading '/' is dropped)
  void snapshot(const httplib::Request& req, httplib::Response& res);
  void stream(const httplib::Request& req, httplib::Response& res);

  // ends every stream (before the HTTP server stops, so that no connection waits for a tick)
  void stop();
  const StreamHub& streams() const { return streams_; }

 private:
  Params parse(const httplib::Request& req, bool stream) const;
  void frame(const std::string& robot, const httplib::Request& req, httplib::Response& res,
             FrameFormat format);

  Service& service_;
  RenderPool* pool_;
  HttpOptions options_;
  StreamHub streams_;
};

}  // namespace pss
