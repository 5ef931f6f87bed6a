// The processes of the many-machines tests, on the helpers of the bridge tests (a child process
// with its output in files, waits, free ports): a nats-server with JetStream of its own (a free
// port, a store in the test's folder) and deploy/local-cluster.sh run as a user would, in the
// foreground, on a block of free ports. Each test skips (GTEST_SKIP, with the reason) when
// nats-server or nginx is not installed.
#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bridge/processes.hpp"

namespace pss::test {

// why a cluster test cannot run here, or empty (nginx lives in sbin, which a user's PATH may lack)
inline std::string missing_cluster_programs(bool nginx = true) {
  if (!on_path("nats-server")) return "nats-server is not installed (scripts/setup.sh)";
  if (nginx && !on_path("nginx") && !std::filesystem::exists("/usr/sbin/nginx"))
    return "nginx is not installed (scripts/setup.sh)";
  return "";
}

// whether nothing holds the loopback port (a bind succeeds)
inline bool port_free(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return ok;
}

// the first of `n` consecutive free ports (local-cluster.sh takes PORT .. PORT+N-1)
inline int free_port_block(int n) {
  std::mt19937 rng(
      static_cast<unsigned>(::getpid()) * 7919u +
      static_cast<unsigned>(std::chrono::steady_clock::now().time_since_epoch().count()));
  for (int attempt = 0; attempt < 200; ++attempt) {
    const int base = 20000 + static_cast<int>(rng() % 30000);
    bool all = true;
    for (int k = 0; k < n && all; ++k) all = port_free(base + k);
    if (all) return base;
  }
  return 0;
}

// resident memory of a process in MiB, from /proc
inline double rss_mib_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1.0;
}

// nats-server -js on a free port of 127.0.0.1, its store in `dir`; stop() and start() again on
// the same port and store (a restart)
class NatsProcess {
 public:
  explicit NatsProcess(std::filesystem::path dir) : dir_(std::move(dir)), port_(free_port()) {
    std::filesystem::create_directories(dir_);
    start();
  }
  NatsProcess(const NatsProcess&) = delete;
  NatsProcess& operator=(const NatsProcess&) = delete;

  // whether it takes connections (within 20 s: a loaded machine starts it slowly)
  bool start() {
    process_ = std::make_unique<Process>(
        "nats-" + std::to_string(++starts_),
        std::vector<std::string>{"nats-server", "-js", "-sd", (dir_ / "store").string(), "-a",
                                 "127.0.0.1", "-p", std::to_string(port_)});
    return wait_for([&] { return listening(port_); }, 20.0);
  }
  void stop() {
    if (process_) process_->stop(SIGTERM);
    process_.reset();
  }
  int port() const { return port_; }
  std::string url() const { return "nats://127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return process_ ? process_->pid() : -1; }  // -1: stopped

 private:
  std::filesystem::path dir_;
  int port_;
  int starts_ = 0;
  std::unique_ptr<Process> process_;
};

// deploy/local-cluster.sh --replicas N --port P --dir D --world office -- OPTIONS, in the
// foreground as a user runs it, or (`from_a_script`) as `local-cluster.sh ... &` in a script,
// a non-interactive shell that starts it with SIGINT ignored; stopped with SIGTERM (which stops
// everything it started). With `foxglove` also --foxglove-port F (another block of free ports).
class LocalCluster {
 public:
  LocalCluster(std::filesystem::path dir, int replicas, std::vector<std::string> serve_options,
               bool from_a_script = false, bool foxglove = false)
      : dir_(std::move(dir)), replicas_(replicas), port_(free_port_block(replicas + 2)) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    std::vector<std::string> args = {
        "bash",    PSS_CLUSTER_SCRIPT,        "--replicas", std::to_string(replicas),
        "--port",  std::to_string(port_),     "--dir",      dir_.string(),
        "--world", office_manifest().string()};
    if (foxglove) {
      // a block apart from the first (free_port_block picks at random)
      do foxglove_port_ = free_port_block(replicas + 1);
      while (foxglove_port_ != 0 && foxglove_port_ <= port_ + replicas + 1 &&
             foxglove_port_ + replicas >= port_);
      args.insert(args.end(), {"--foxglove-port", std::to_string(foxglove_port_)});
    }
    args.push_back("--");
    args.insert(args.end(), serve_options.begin(), serve_options.end());
    if (from_a_script)
      args.insert(args.begin(),
                  {"bash", "-c", R"("$@" & echo $! >"$0"; wait)", (dir_ / "script.pid").string()});
    script_ = std::make_unique<Process>("local-cluster", args,
                                        std::vector<std::string>{"PSS_BINARY=" PSS_BINARY});
    script_pid_ = script_->pid();
    if (from_a_script) {
      wait_for([&] { return std::filesystem::exists(dir_ / "script.pid"); }, 10.0);
      std::ifstream(dir_ / "script.pid") >> script_pid_;
    }
    // its line "local-cluster.sh: http://..." once everything takes connections (three replicas
    // load the world at once on a loaded 2-core machine: up to two minutes)
    started_ = port_ > 0 &&
               wait_for(
                   [&] {
                     return script_->out().find("local-cluster.sh: http://") != std::string::npos ||
                            !script_->running();
                   },
                   120.0) &&
               script_->running();
  }
  // the script alone is signalled (not its process group): stopping what it started is its job
  ~LocalCluster() {
    if (script_->running() && script_pid_ > 0) ::kill(script_pid_, SIGTERM);
    script_->stop(0);  // waits for it (and the shell that started it in the background)
  }
  LocalCluster(const LocalCluster&) = delete;
  LocalCluster& operator=(const LocalCluster&) = delete;

  bool started() const { return started_; }
  // the script's own process, and whether it (with the shell that started it) still runs
  pid_t script_pid() const { return script_pid_; }
  bool running() { return script_->running(); }
  // what it said, for a failure message
  std::string output() const { return script_->out() + script_->err(); }
  int port() const { return port_; }                   // nginx
  int replica_port(int k) const { return port_ + k; }  // k = 1 .. N
  int nats_port() const { return port_ + replicas_ + 1; }
  // nginx's Foxglove port, and replica k's (0 without foxglove)
  int foxglove_port() const { return foxglove_port_; }
  int replica_foxglove_port(int k) const { return foxglove_port_ + k; }
  std::string nats_url() const { return "nats://127.0.0.1:" + std::to_string(nats_port()); }
  const std::filesystem::path& dir() const { return dir_; }
  // the pid in D/pids/NAME.pid, or -1
  pid_t pid_of(const std::string& name) const {
    std::ifstream in(dir_ / "pids" / (name + ".pid"));
    long pid = -1;
    in >> pid;
    return static_cast<pid_t>(pid);
  }

 private:
  std::filesystem::path dir_;
  int replicas_;
  int port_;
  int foxglove_port_ = 0;
  std::unique_ptr<Process> script_;
  pid_t script_pid_ = -1;
  bool started_ = false;
};

}  // namespace pss::test
