// pss_nats_load: the JetStream publish latency of syncs, as `pss serve --nats` publishes them
// (the SyncBus: one publish at a time per robot, each naming the robot's last stream sequence,
// the reply waited for), without HTTP. --threads publishers, each for its share of --robots
// robots, back to back for --duration seconds. Prints one JSON object: publishes, publishes/s,
// refusals (a stale expectation: none when nothing else publishes these robots), p50/p90/p99/max
// latency.
//
//   pss_nats_load --nats nats://127.0.0.1:4222 [--robots 100] [--threads 4] [--duration 20]
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "pss/predictor/sync_message.hpp"
#include "pss/server/sync_bus.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::string nats;
  int robots = 100, threads = 4;
  double duration = 20.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--nats")
      nats = v;
    else if (k == "--robots")
      robots = std::stoi(v);
    else if (k == "--threads")
      threads = std::stoi(v);
    else if (k == "--duration")
      duration = std::stod(v);
    else {
      std::cerr << "pss_nats_load: unknown option " << k << "\n";
      return 2;
    }
  }
  try {
    pss::NatsOptions options;
    options.servers = pss::parse_nats_servers(nats);
    const auto bus = pss::connect_nats(options);

    std::mutex mutex;
    std::vector<double> latencies;
    std::atomic<std::uint64_t> refused{0};
    std::atomic<bool> stop{false};
    std::vector<std::thread> publishers;
    const double stamp0 = unix_now();
    // robots of this run only (a run before it left its own in the stream)
    const std::string prefix = "bench" + std::to_string(::getpid()) + "-";
    for (int p = 0; p < threads; ++p)
      publishers.emplace_back([&, p] {
        // each robot's last stream sequence, as a replica keeps it
        std::vector<std::uint64_t> seq(static_cast<std::size_t>(robots), 0);
        std::vector<double> mine;
        for (int round = 0; !stop; ++round)
          for (int r = p; r < robots && !stop; r += threads) {
            pss::SyncMessage m;
            m.robot = prefix + std::to_string(r);
            m.stamp = stamp0 + 0.001 * round;
            m.pose = {3.0, 2.0, 0.0};
            m.v = 0.3;
            m.goal = Eigen::Vector2d(8.0, 4.0);
            const auto t0 = Clock::now();
            const pss::Published got =
                bus->publish(m.robot, pss::to_json(m).dump(), seq[static_cast<std::size_t>(r)]);
            mine.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
            if (!got.stored) ++refused;
            seq[static_cast<std::size_t>(r)] = got.newest.seq;
          }
        const std::lock_guard lock(mutex);
        latencies.insert(latencies.end(), mine.begin(), mine.end());
      });
    const auto start = Clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(duration));
    stop = true;
    for (auto& t : publishers) t.join();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();

    std::sort(latencies.begin(), latencies.end());
    const auto ms = [&](double q) {
      return latencies.empty()
                 ? 0.0
                 : 1000.0 * latencies[std::min(latencies.size() - 1,
                                               static_cast<std::size_t>(q * latencies.size()))];
    };
    nlohmann::ordered_json out = {
        {"robots", robots},
        {"threads", threads},
        {"seconds", elapsed},
        {"publishes", latencies.size()},
        {"publishes_per_s", static_cast<double>(latencies.size()) / elapsed},
        {"refused", refused.load()},
        {"p50_ms", ms(0.50)},
        {"p90_ms", ms(0.90)},
        {"p99_ms", ms(0.99)},
        {"max_ms", latencies.empty() ? 0.0 : 1000.0 * latencies.back()}};
    std::cout << out.dump(2) << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "pss_nats_load: " << e.what() << "\n";
    return 1;
  }
}
