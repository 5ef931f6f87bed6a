// pss serve: the HTTP service of DESIGN.md — sync intake over HTTP (and UDP with --udp-port),
// predicted states, sync logs and rendered frames for browser viewers — until SIGINT/SIGTERM.
#include <malloc.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/world_options.hpp"
#include "format.hpp"
#include "pss/predictor/mission.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/robot.hpp"
#include "pss/predictor/world.hpp"
#include "pss/renderer/gl_context.hpp"
#include "pss/server/demo_robot.hpp"
#include "pss/server/foxglove_server.hpp"
#include "pss/server/http_server.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/render_pool.hpp"
#include "pss/server/service.hpp"
#include "pss/server/sync_bus.hpp"
#include "pss/server/udp_intake.hpp"

namespace pss::cli {

namespace {

// whether only this machine reaches `host`: 127.0.0.0/8, ::1 or localhost
bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

// a number option within [lo, hi]
double in_range(const Args& args, const char* name, double fallback, double lo, double hi) {
  const double v = args.number_or(name, fallback);
  if (!(v >= lo && v <= hi))
    throw Error("--" + std::string(name) + ": expected " + format_exact(lo) + ".." +
                format_exact(hi));
  return v;
}

}  // namespace

int run_serve(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"port", "N", "HTTP port (default 8080; 0: any free port, printed on start)"},
      {"bind", "ADDR", "address to listen on (default 127.0.0.1: this machine only)"},
      {"udp-port", "N", "also take sync messages as UDP datagrams on this port"},
      {"sync-token", "TOKEN",
       "every sync must carry this token (default: $PSS_SYNC_TOKEN; none when unset)"},
      {"data-dir", "D", "append every accepted sync to D/robots/ID.jsonl; reload them on start"},
      {"nats", "URL[,URL..]",
       "many replicas: syncs through the NATS JetStream stream PSS_SYNCS (the store; no "
       "--data-dir)"},
      {"nats-keep", "N",
       "syncs per robot the stream keeps, when this server creates it (default 10000)"},
      {"nats-replicas", "N",
       "copies of the stream in a JetStream cluster, when this server creates it (default 1)"},
      {"nats-timeout", "S",
       "a sync not acknowledged by JetStream within S seconds answers 503 (default 2)"},
      {"clock-offset", "S", "robot time = server Unix time + S seconds (default 0)"},
      {"gl", "osmesa|egl", "OpenGL backend of the render workers (default: $PSS_GL, else osmesa)"},
      {"render-threads", "N", "render workers, each with its own GL context (default 2)"},
      {"render-queue", "N", "frame requests that may wait for a worker (default 32)"},
      {"frame-cache-mib", "MIB", "memory for cached PNG frames (default 32)"},
      {"frame-max-age", "S",
       "frames with an explicit t: Cache-Control max-age for shared caches (default 1; 0: none)"},
      {"allow-anonymous-sync", "",
       "let --bind name an address other machines reach without a --sync-token"},
      {"max-robots", "N", "robots known at most (default 1000)"},
      {"max-streams", "N", "MJPEG streams open at once (default 32; one more answers 503)"},
      {"live-predictors", "N",
       "robots whose PSS rollout stays in memory between requests (default 16; others rebuild it)"},
      {"idle-evict", "S",
       "a robot neither synced nor viewed for S seconds leaves memory (default 600; 0: never)"},
      {"max-future", "S",
       "refuse syncs stamped more than S seconds ahead of the server's clock (default 60)"},
      {"log-max-mib", "MIB", "each robot's sync log on disk at most this (default 64)"},
      {"planner-cache-mib", "MIB",
       "memory for the planner's value functions, those in use included (default 64)"},
      {"max-connections", "N",
       "HTTP connections at most (default 256; beyond them the longest waiting gives way, or 503)"},
      {"read-timeout", "S",
       "a request's header, and then its body, must arrive within S seconds (default 10)"},
      {"foxglove-port", "N",
       "also serve Foxglove/Lichtblick on this port (Foxglove WebSocket protocol, same --bind; 0: "
       "any free port; 8765 is the usual one)"},
      {"foxglove-rate", "HZ", "Foxglove messages a second of each robot (default 10, at most 30)"},
      {"max-foxglove-clients", "N",
       "Foxglove clients at once (default 32; the next is refused with close code 1013)"},
      {"demo", "", "add a demo robot driving the world's mission and posting syncs with loss"},
      {"demo-mission", "M", "the demo's mission (default samples/missions/office-delivery.json)"},
  };
  prepend_world_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "serve",
        "--world W [--port 8080] [--bind 127.0.0.1] [--udp-port N] [--sync-token TOKEN] "
        "[--allow-anonymous-sync] [--data-dir D | --nats URL[,URL..] [--nats-keep 10000] "
        "[--nats-replicas 1] [--nats-timeout 2]] [--log-max-mib 64] [--idle-evict 600] "
        "[--max-future 60] [--max-connections 256] [--read-timeout 10] [--planner-cache-mib 64] "
        "[--clock-offset S] [--gl osmesa|egl] [--render-threads 2] [--max-streams 32] "
        "[--foxglove-port N [--foxglove-rate 10] [--max-foxglove-clients 32]] [--demo]",
        "Runs the PSS service: robots push sync messages (POST /api/v1/robots/ID/sync, or UDP);\n"
        "viewers get predicted states (/api/v1/robots/ID/state), frames\n"
        "(/api/v1/robots/ID/frame.png, frame.jpg) and MJPEG streams (stream.mjpeg, and /stream,\n"
        "/snapshot as ROS web_video_server has them); the browser viewer is at /. With\n"
        "--foxglove-port, Foxglove and Lichtblick connect to ws://HOST:N (channels /map, /tf,\n"
        "/pss/ID/pose, /pss/ID/scene, /pss/ID/sync). Stops on SIGINT/SIGTERM.",
        specs);
    return 0;
  }

  // the cheap checks first
  const int port = static_cast<int>(args.integer_or("port", 8080, 0, 65535));
  const std::string bind = args.string_or("bind", "127.0.0.1");
  // -1: no UDP intake
  const int udp_port = static_cast<int>(args.integer_or("udp-port", -1, 0, 65535));
  ServiceOptions service_options;
  if (args.has("sync-token")) {
    service_options.sync_token = args.string("sync-token");
  } else if (const char* env = std::getenv("PSS_SYNC_TOKEN"); env != nullptr && *env != '\0') {
    service_options.sync_token = env;
  }
  if (service_options.sync_token && service_options.sync_token->empty())
    throw Error(
        "--sync-token: must not be empty (leave it out, and $PSS_SYNC_TOKEN unset, to "
        "take syncs without a token)");
  // anyone who reaches the port could post syncs: beyond this machine, only with a token
  if (!is_loopback(bind) && !service_options.sync_token && !args.flag("allow-anonymous-sync"))
    throw Error("--bind: " + bind +
                " is reachable from other machines; give --sync-token (or $PSS_SYNC_TOKEN), or "
                "--allow-anonymous-sync to let anyone post syncs");
  service_options.clock_offset = args.number_or("clock-offset", 0.0);
  if (args.has("data-dir")) service_options.data_dir = args.string("data-dir");
  NatsOptions nats_options;
  if (args.has("nats")) {
    if (args.has("data-dir"))
      throw Error("--data-dir: not used with --nats (the stream is the store)");
    nats_options.servers = parse_nats_servers(args.string("nats"));
    nats_options.keep_per_robot = args.integer_or("nats-keep", 10000, 1, 1000000000);
    nats_options.stream_replicas = static_cast<int>(args.integer_or("nats-replicas", 1, 1, 5));
    nats_options.timeout = in_range(args, "nats-timeout", 2.0, 0.05, 60.0);
  }
  service_options.max_robots =
      static_cast<std::size_t>(args.integer_or("max-robots", 1000, 1, 1000000));
  service_options.live_predictors =
      static_cast<std::size_t>(args.integer_or("live-predictors", 16, 1, 100000));
  service_options.idle_evict = in_range(args, "idle-evict", 600.0, 0.0, 1e9);
  service_options.max_future = in_range(args, "max-future", 60.0, 0.0, 1e9);
  service_options.log_max_bytes =
      static_cast<std::uint64_t>(in_range(args, "log-max-mib", 64.0, 0.01, 1e6) * 1024 * 1024);
  PlannerParams planner_params;
  planner_params.cache_budget_mib = in_range(args, "planner-cache-mib", 64.0, 0.0, 1e6);
  HttpOptions http_options;
  http_options.connections.max_connections =
      static_cast<std::size_t>(args.integer_or("max-connections", 256, 1, 100000));
  http_options.connections.header_timeout = in_range(args, "read-timeout", 10.0, 0.1, 3600.0);
  http_options.connections.body_timeout = http_options.connections.header_timeout;
  RenderPoolOptions render_options;
  render_options.backend =
      args.has("gl") ? parse_gl_backend(args.string("gl")) : gl_backend_from_env(GlBackend::osmesa);
  render_options.threads = static_cast<int>(args.integer_or("render-threads", 2, 1, 64));
  render_options.queue_capacity =
      static_cast<std::size_t>(args.integer_or("render-queue", 32, 16, 100000));
  render_options.cache_mib = args.number_or("frame-cache-mib", 32.0);
  http_options.frame_max_age = static_cast<int>(args.integer_or("frame-max-age", 1, 0, 86400));
  http_options.max_streams = static_cast<std::size_t>(args.integer_or("max-streams", 32, 0, 10000));
  // every stream holds a connection worker while it is open: keep as many again for the rest
  http_options.connections.workers =
      std::max(http_options.connections.workers, static_cast<int>(http_options.max_streams) + 32);
  if (!(render_options.cache_mib >= 0.0 && render_options.cache_mib <= 65536.0))
    throw Error("--frame-cache-mib: expected 0..65536");
  // -1: no Foxglove server
  const int foxglove_port = static_cast<int>(args.integer_or("foxglove-port", -1, 0, 65535));
  FoxgloveOptions foxglove_options;
  foxglove_options.rate = in_range(args, "foxglove-rate", 10.0, 0.1, 30.0);
  foxglove_options.max_clients =
      static_cast<std::size_t>(args.integer_or("max-foxglove-clients", 32, 1, 10000));
  if (foxglove_port < 0 && (args.has("foxglove-rate") || args.has("max-foxglove-clients")))
    throw Error("--foxglove-rate, --max-foxglove-clients: need --foxglove-port");

  // memory stays flat under load: frames are allocated by the render threads and freed by
  // others; with glibc's defaults every thread's arena keeps what it freed and the resident size
  // creeps up. Few arenas, and the free pages handed back every few seconds (below).
  mallopt(M_ARENA_MAX, 4);

  // SIGINT/SIGTERM are taken by sigwait below; every thread started from here inherits the mask
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  const auto world = load_world(args);
  const ValueIterationPlanner planner(*world, planner_params);
  std::optional<Mission> mission;
  if (args.flag("demo"))
    mission = load_mission(args.string_or("demo-mission", (models_dir().parent_path() / "samples" /
                                                           "missions" / "office-delivery.json")
                                                              .string()),
                           *world);
  Metrics metrics;
  // the stream first: the service starts with every robot's newest sync from it
  std::unique_ptr<SyncBus> bus;
  if (!nats_options.servers.empty()) bus = connect_nats(nats_options);
  service_options.bus = bus.get();
  Service service(*world, planner, service_options, metrics);
  RenderPool pool(*world, render_options, metrics);
  HttpServer http(service, metrics, &pool, http_options);
  const int bound = http.bind(bind, port);
  std::unique_ptr<UdpIntake> udp;
  if (udp_port >= 0) udp = std::make_unique<UdpIntake>(service, metrics, bind, udp_port);
  std::unique_ptr<FoxgloveServer> foxglove;
  int foxglove_bound = 0;
  if (foxglove_port >= 0) {
    foxglove = std::make_unique<FoxgloveServer>(service, metrics, foxglove_options);
    foxglove_bound = foxglove->bind(bind, foxglove_port);
  }
  std::unique_ptr<DemoRobot> demo;
  if (mission)
    demo = std::make_unique<DemoRobot>(service, *world, planner, *mission, DemoOptions{});
  http.start();
  if (foxglove) foxglove->start();
  std::cout << "pss serve: " << world->name() << " on http://" << bind << ":" << bound << "/"
            << (udp ? " (UDP syncs on port " + std::to_string(udp->port()) + ")" : "")
            << (foxglove ? " (Foxglove on ws://" + bind + ":" + std::to_string(foxglove_bound) + ")"
                         : "")
            << (service.requires_token() ? ", syncs need the token" : "") << ", "
            << service.robot_ids().size()
            << (bus ? " robots from the stream PSS_SYNCS at " + args.string("nats")
                    : std::string(" robots reloaded"))
            << std::endl;

  const timespec trim_period{5, 0};
  while (sigtimedwait(&stop_signals, nullptr, &trim_period) < 0) malloc_trim(0);
  std::cout << "pss serve: stopping" << std::endl;
  demo.reset();
  if (foxglove) foxglove->stop();
  if (udp) udp->stop();
  http.stop();
  return 0;
}

}  // namespace pss::cli
