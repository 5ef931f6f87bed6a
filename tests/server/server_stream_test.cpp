// frame.jpg, stream.mjpeg, their web_video_server aliases and plan.png over loopback, with the
// render pool (OSMesa, or $PSS_GL): JPEG frames that match the PNG ones, paced MJPEG parts that
// parse, renders shared by the streams of one robot, 503 beyond max_streams, a client that stops
// reading dropped while the others stream on, bad parameters as 400 JSON, and the plan's bounds.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "gtest/gtest.h"
#include "load/mjpeg_parser.hpp"
#include "office_fixture.hpp"
#include "pss/renderer/gl_context.hpp"
#include "pss/renderer/image.hpp"
#include "pss/renderer/jpeg.hpp"
#include "pss/server/http_server.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/render_pool.hpp"
#include "pss/server/service.hpp"
#include "pss/server/stream_hub.hpp"

// after Eigen (see http_server.cpp)
#include <httplib.h>

namespace pss {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::uint8_t> bytes_of(const std::string& s) {
  return {s.begin(), s.end()};
}

Image png_image(const std::string& body) {
  const auto path = test::output_dir() / "server_stream_frame.png";
  std::ofstream(path, std::ios::binary) << body;
  return read_png(path);
}

double mean_abs_error(const Image& a, const Image& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) sum += std::abs(a.pixels[i] - b.pixels[i]);
  return sum / static_cast<double>(a.pixels.size());
}

class StreamServerTest : public test::OfficeTest {
 protected:
  // a robot driving along the corridor from the service's now (the real clock: streams show now)
  void start(std::size_t max_streams = 32) {
    service_ = std::make_unique<Service>(*world_, *planner_, ServiceOptions{}, metrics_);
    RenderPoolOptions render;
    render.threads = 2;
    render.backend = gl_backend_from_env(GlBackend::osmesa);
    pool_ = std::make_unique<RenderPool>(*world_, render, metrics_);
    HttpOptions options;
    options.max_streams = max_streams;
    http_ = std::make_unique<HttpServer>(*service_, metrics_, pool_.get(), options);
    port_ = http_->bind("127.0.0.1", 0);
    http_->start();
    stamp_ = service_->now();
    std::ostringstream body;
    body.precision(17);
    body << R"({"stamp": )" << stamp_ << R"(, "pose": {"x": 3.0, "y": 0.0, "theta": 0.0}, )"
         << R"("velocity": {"v": 0.8, "omega": 0.0}, "goal": {"x": 12.0, "y": 0.0}})";
    ASSERT_EQ(client().Post("/api/v1/robots/r/sync", body.str(), "application/json")->status, 200);
  }
  void TearDown() override {
    if (http_) http_->stop();
    http_.reset();
    pool_.reset();
    service_.reset();
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(60, 0);
    return c;
  }

  // reads `parts` parts of the stream at `path` (or until `seconds` pass); the response
  // headers go to `headers`
  std::vector<test::MjpegPart> read_stream(const std::string& path, std::size_t parts,
                                           double seconds = 30.0,
                                           httplib::Headers* headers = nullptr,
                                           std::vector<double>* arrivals = nullptr) const {
    test::MjpegParser parser("pssframe");
    std::vector<test::MjpegPart> out;
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    auto c = client();
    auto r = c.Get(
        path.c_str(),
        [&](const httplib::Response& res) {
          if (headers) *headers = res.headers;
          return res.status == 200;
        },
        [&](const char* data, std::size_t size) {
          EXPECT_TRUE(parser.feed(data, size)) << parser.error();
          for (auto& p : parser.take()) {
            out.push_back(std::move(p));
            if (arrivals)
              arrivals->push_back(
                  std::chrono::duration<double>(Clock::now().time_since_epoch()).count());
          }
          return out.size() < parts && Clock::now() < end;
        });
    return out;
  }

  Metrics metrics_;
  std::unique_ptr<Service> service_;
  std::unique_ptr<RenderPool> pool_;
  std::unique_ptr<HttpServer> http_;
  int port_ = 0;
  double stamp_ = 0.0;
};

TEST_F(StreamServerTest, FrameJpgIsThePngFrameAsJpeg) {
  start();
  const std::string query = "?t=" + std::to_string(stamp_ + 1.0) + "&width=160&height=120";
  auto jpeg = client().Get(("/api/v1/robots/r/frame.jpg" + query).c_str());
  auto png = client().Get(("/api/v1/robots/r/frame.png" + query).c_str());
  ASSERT_EQ(jpeg->status, 200) << jpeg->body;
  ASSERT_EQ(png->status, 200) << png->body;
  EXPECT_EQ(jpeg->get_header_value("Content-Type"), "image/jpeg");
  const Image a = decode_jpeg(bytes_of(jpeg->body)), b = png_image(png->body);
  ASSERT_EQ(a.width, 160);
  ASSERT_EQ(a.height, 120);
  // the same render: JPEG at quality 80 differs from the lossless PNG by a few levels on edges
  EXPECT_LT(mean_abs_error(a, b), 4.0);
  EXPECT_NE(jpeg->get_header_value("ETag"), png->get_header_value("ETag"));
  auto cached = client().Get(("/api/v1/robots/r/frame.jpg" + query).c_str(),
                             {{"If-None-Match", jpeg->get_header_value("ETag")}});
  EXPECT_EQ(cached->status, 304);
  // quality trades size for fidelity
  auto low = client().Get(("/api/v1/robots/r/frame.jpg" + query + "&quality=10").c_str());
  ASSERT_EQ(low->status, 200);
  EXPECT_LT(low->body.size(), jpeg->body.size());
  // web_video_server's snapshot is the same frame
  auto snapshot = client().Get(("/snapshot?topic=/r&" + query.substr(1)).c_str());
  ASSERT_EQ(snapshot->status, 200);
  EXPECT_EQ(snapshot->body, jpeg->body);
}

TEST_F(StreamServerTest, OverlaysDrawPathTargetLaserAndSonar) {
  start();
  const std::string base = "/api/v1/robots/r/frame.png?camera=top&width=320&height=240&t=" +
                           std::to_string(stamp_ + 0.5);
  const Image plain = png_image(client().Get((base + "&overlays=").c_str())->body);
  for (const char* overlay : {"goal", "path", "target", "laser", "sonar"}) {
    auto r = client().Get((base + "&overlays=" + overlay).c_str());
    ASSERT_EQ(r->status, 200) << overlay << ": " << r->body;
    EXPECT_GT(mean_abs_error(plain, png_image(r->body)), 0.0) << overlay << " draws nothing";
  }
}

TEST_F(StreamServerTest, StreamSendsPacedJpegPartsOfTheMovingRobot) {
  start();
  httplib::Headers headers;
  const auto begin = Clock::now();
  const auto parts = read_stream(
      "/api/v1/robots/r/stream.mjpeg?camera=follow&width=320&height=240&fps=10", 8, 30.0, &headers);
  const double elapsed = std::chrono::duration<double>(Clock::now() - begin).count();
  ASSERT_EQ(parts.size(), 8u);
  ASSERT_EQ(headers.count("Content-Type"), 1u);
  EXPECT_EQ(headers.find("Content-Type")->second, "multipart/x-mixed-replace; boundary=pssframe");
  // 8 parts at 10 fps: the first at once, then one per 100 ms tick (0.7 s). A stall (a stream
  // waiting on a render or a client) would last the 10 s write or the 30 s frame timeout; 5 s
  // leaves room for a sanitizer build on a loaded machine and still tells one
  EXPECT_GT(elapsed, 0.6);
  EXPECT_LT(elapsed, 5.0);
  double last_t = 0.0;
  for (const auto& p : parts) {
    EXPECT_EQ(p.headers.at("content-type"), "image/jpeg");
    const double t = std::stod(p.headers.at("x-timestamp"));
    EXPECT_GT(t, last_t);  // every part a later robot time
    last_t = t;
    const Image img = decode_jpeg(bytes_of(p.body));
    EXPECT_EQ(img.width, 320);
    EXPECT_EQ(img.height, 240);
  }
  // the robot drives at 0.8 m/s: the follow camera's view changes from part to part
  EXPECT_NE(parts.front().body, parts.back().body);
  // the client went: its stream closes at its next write, one tick (100 ms) later
  for (int i = 0; i < 100 && http_->streams().active() != 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(http_->streams().active(), 0u);
}

TEST_F(StreamServerTest, StreamsOfOneRobotShareOneRenderPerTick) {
  start();
  constexpr int kViewers = 6;
  std::vector<std::thread> viewers;
  std::atomic<int> parts{0};
  for (int i = 0; i < kViewers; ++i) {
    viewers.emplace_back([&] {
      parts += static_cast<int>(
          read_stream("/stream?topic=r&type=mjpeg&width=320&height=240&fps=10", 10).size());
    });
  }
  for (auto& v : viewers) v.join();
  EXPECT_EQ(parts.load(), kViewers * 10);
  const StreamCounters c = http_->streams().counters();
  // every part read was handed over; a viewer may be handed a frame or two more after its client
  // has read its ten and before the server sees that client gone (it writes into the socket's
  // buffer meanwhile), the later the more loaded the machine
  EXPECT_GE(c.delivered, static_cast<std::uint64_t>(kViewers * 10));
  // one render per tick for all six, not one per viewer: about 10, and far below 60 even when
  // viewers that open a little apart render their first frames alone
  EXPECT_LE(c.rendered, static_cast<std::uint64_t>(kViewers * 10 / 3)) << c.rendered << " renders";
}

TEST_F(StreamServerTest, BeyondMaxStreamsA503AndTheSlotComesBack) {
  start(/*max_streams=*/1);
  std::atomic<bool> release{false};
  std::thread holder([&] {
    test::MjpegParser parser("pssframe");
    client().Get("/api/v1/robots/r/stream.mjpeg?width=64&height=48&fps=5",
                 [&](const char*, std::size_t) { return !release.load(); });
  });
  for (int i = 0; i < 200 && http_->streams().active() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(http_->streams().active(), 1u);
  auto refused = client().Get("/api/v1/robots/r/stream.mjpeg?width=64&height=48");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 503);
  EXPECT_EQ(refused->get_header_value("Retry-After"), "1");
  const auto j = nlohmann::json::parse(refused->body);
  EXPECT_EQ(j["error"], "too many streams: 1 are open (--max-streams 1); retry later");
  release = true;
  holder.join();
  for (int i = 0; i < 200 && http_->streams().active() != 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(read_stream("/api/v1/robots/r/stream.mjpeg?width=64&height=48", 2).size(), 2u);
}

TEST_F(StreamServerTest, AClientThatStopsReadingIsDroppedWhileOthersStreamOn) {
  start();
  // a client with a tiny receive window that asks for a big, fast stream and never reads
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  const int small = 4096;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port_));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  const std::string request =
      "GET /api/v1/robots/r/stream.mjpeg?width=1280&height=960&quality=100&fps=30 HTTP/1.1\r\n"
      "Host: 127.0.0.1\r\n\r\n";
  ASSERT_EQ(::send(fd, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
  for (int i = 0; i < 200 && http_->streams().active() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(http_->streams().active(), 1u);

  // meanwhile a reading viewer gets every frame at its rate: 30 parts at 10 fps, never held up
  // by the stalled one (that would be a gap of the write timeout, 10 s); on a loaded machine a
  // part may come a few ticks late, so gaps up to 1 s pass
  const auto begin = Clock::now();
  std::vector<double> arrivals;
  const auto parts = read_stream("/api/v1/robots/r/stream.mjpeg?width=320&height=240", 30, 20.0,
                                 nullptr, &arrivals);
  EXPECT_EQ(parts.size(), 30u);
  double longest = 0.0;
  for (std::size_t i = 1; i < arrivals.size(); ++i)
    longest = std::max(longest, arrivals[i] - arrivals[i - 1]);
  EXPECT_LT(longest, 1.0) << "a part came " << longest << " s after the one before";

  // the stalled stream is dropped once its socket buffers are full and the write timeout (10 s)
  // passes, up to twice when a frame was half written: 17.6 s on the idle 2-core machine, up to
  // 60 s allowed for a loaded one (or a sanitizer build) rendering its 1280 x 960 frames slowly
  double dropped_after = -1.0;
  for (int i = 0; i < 1200; ++i) {
    if (http_->streams().active() == 0) {
      dropped_after = std::chrono::duration<double>(Clock::now() - begin).count();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ::close(fd);
  EXPECT_GT(dropped_after, 0.0) << "the stalled stream was never dropped";
  std::cout << "stalled stream dropped after " << dropped_after << " s\n";
  // and the server still answers at once
  EXPECT_EQ(client().Get("/healthz")->status, 200);
}

TEST_F(StreamServerTest, BadParametersAre400WithAJsonError) {
  start();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/api/v1/robots/r/frame.jpg?quality=0", "quality: expected an integer 1..100, got '0'"},
      {"/api/v1/robots/r/frame.jpg?quality=high", "quality: expected a finite number, got 'high'"},
      {"/api/v1/robots/r/frame.jpg?overlays=goal,x",
       "overlays: expected a comma list of goal, "
       "path, target, laser, sonar, got 'x'"},
      {"/api/v1/robots/r/frame.jpg?predictor=best",
       "predictor: expected pss, extrapolation or both, got 'best'"},
      {"/api/v1/robots/r/frame.jpg?camera=roof",
       "camera: no camera 'roof' (known: corridor, lobby, office_1, overview, follow, top, "
       "onboard)"},
      {"/api/v1/robots/r/frame.jpg?width=5000", "width: expected an integer 1..1920, got '5000'"},
      {"/api/v1/robots/r/stream.mjpeg?fps=0", "fps: expected a rate above 0 and at most 30, got 0"},
      {"/api/v1/robots/r/stream.mjpeg?fps=60",
       "fps: expected a rate above 0 and at most 30, got 60"},
      {"/api/v1/robots/r/stream.mjpeg?t=5",
       "t: a stream shows the server's now; t is for frame.png and frame.jpg"},
      {"/stream?topic=r&type=h264", "type: only mjpeg streams are served, got 'h264'"},
      {"/stream", "topic: expected the robot id (?topic=ID)"},
      {"/snapshot?topic=", "topic: expected the robot id (?topic=ID)"},
      {"/snapshot?topic=bad%20id", "robot id 'bad id' does not match [A-Za-z0-9_-]{1,64}"},
      {"/api/v1/plan.png?width=0", "width: expected an integer 1..1920, got '0'"},
  };
  for (const auto& [path, message] : cases) {
    auto r = client().Get(path.c_str());
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 400) << path << ": " << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json") << path;
    const auto j = nlohmann::json::parse(r->body, nullptr, false);
    ASSERT_TRUE(j.is_object()) << path << ": " << r->body;
    EXPECT_EQ(j["error"], message) << path;
  }
  for (const char* path : {"/api/v1/robots/nobody/stream.mjpeg", "/stream?topic=nobody",
                           "/api/v1/robots/nobody/frame.jpg"}) {
    auto r = client().Get(path);
    EXPECT_EQ(r->status, 404) << path;
    EXPECT_EQ(nlohmann::json::parse(r->body)["error"], "no robot 'nobody'") << path;
  }
  EXPECT_EQ(http_->streams().active(), 0u);
}

TEST_F(StreamServerTest, PlanShowsTheWorldWithoutRobotsAndSaysWhere) {
  start();
  auto plan = client().Get("/api/v1/plan.png?width=400&height=300");
  ASSERT_EQ(plan->status, 200) << plan->body;
  EXPECT_EQ(plan->get_header_value("Content-Type"), "image/png");
  std::vector<double> b;
  std::stringstream list(plan->get_header_value("X-PSS-Bounds"));
  for (std::string v; std::getline(list, v, ',');) b.push_back(std::stod(v));
  ASSERT_EQ(b.size(), 4u);
  // the rectangle holds the whole world and has the image's aspect
  const auto area = world_->area();
  EXPECT_LE(b[0], area.min().x());
  EXPECT_LE(b[1], area.min().y());
  EXPECT_GE(b[2], area.max().x());
  EXPECT_GE(b[3], area.max().y());
  EXPECT_NEAR((b[2] - b[0]) / (b[3] - b[1]), 400.0 / 300.0, 1e-3);  // float matrices

  // the robot drawn by the top camera lies where the bounds put its pose
  const Image empty = png_image(plan->body);
  auto top = client().Get(("/api/v1/robots/r/frame.png?camera=top&width=400&height=300&overlays="
                           "&predictor=extrapolation&t=" +
                           std::to_string(stamp_))
                              .c_str());
  const Image with = png_image(top->body);
  double sx = 0, sy = 0, n = 0;
  for (int y = 0; y < 300; ++y)
    for (int x = 0; x < 400; ++x) {
      const auto *p = empty.at(x, y), *q = with.at(x, y);
      if (std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > 30)
        sx += x + 0.5, sy += y + 0.5, n += 1;
    }
  ASSERT_GT(n, 10.0);
  const double px = (3.0 - b[0]) / (b[2] - b[0]) * 400, py = (b[3] - 0.0) / (b[3] - b[1]) * 300;
  // the centroid of the robot's pixels: within 2 px of its pose (the body is round but its
  // head and sensors are not quite centred)
  EXPECT_NEAR(sx / n, px, 2.0);
  EXPECT_NEAR(sy / n, py, 2.0);
}

}  // namespace
}  // namespace pss
