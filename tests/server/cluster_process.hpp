// The processes of the many-machines tests: a nats-server with JetStream of its own (a free
// port, a store in the test's folder) and deploy/local-cluster.sh run as a user would, in the
// foreground, with the ports it was given. Each test skips (GTEST_SKIP, with the reason) when
// nats-server or nginx is not installed.
#pragma once

#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "test_paths.hpp"

namespace pss::test {

// the path of an executable on the PATH, or empty
inline std::string find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string all = path != nullptr ? path : "/usr/bin:/usr/sbin";
  all += ":/usr/sbin:/sbin";  // nginx lives in sbin, which a user's PATH may lack
  std::size_t start = 0;
  while (start <= all.size()) {
    const std::size_t colon = std::min(all.find(':', start), all.size());
    const std::filesystem::path p = std::filesystem::path(all.substr(start, colon - start)) / name;
    if (::access(p.c_str(), X_OK) == 0) return p.string();
    start = colon + 1;
  }
  return "";
}

// why a cluster test cannot run here, or empty
inline std::string missing_cluster_programs(bool nginx = true) {
  if (find_program("nats-server").empty()) return "nats-server is not installed (scripts/setup.sh)";
  if (nginx && find_program("nginx").empty()) return "nginx is not installed (scripts/setup.sh)";
  return "";
}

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

// whether 127.0.0.1:port takes connections within `seconds`
inline bool wait_for_port(int port, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(seconds));
  while (std::chrono::steady_clock::now() < deadline) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    ::close(fd);
    if (ok) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

inline pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& log,
                   int stdout_fd = -1) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);  // its own group: a stop reaches what it started too
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    ::dup2(stdout_fd >= 0 ? stdout_fd : out, 1);
    ::dup2(out, 2);
    std::vector<std::string> all = args;
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

// sends `signal`, waits up to `seconds` for the process to end, then kills it; its exit status
inline int stop_process(pid_t pid, int signal, double seconds = 30.0) {
  if (pid <= 0) return -1;
  ::kill(pid, signal);
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(seconds));
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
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
  explicit NatsProcess(std::filesystem::path dir) : dir_(std::move(dir)) {
    std::filesystem::create_directories(dir_);
    port_ = free_port_block(1);
    start();
  }
  ~NatsProcess() { stop(); }
  NatsProcess(const NatsProcess&) = delete;
  NatsProcess& operator=(const NatsProcess&) = delete;

  // whether it takes connections (within 20 s: a loaded machine starts it slowly)
  bool start() {
    pid_ = spawn({"nats-server", "-js", "-sd", (dir_ / "store").string(), "-a", "127.0.0.1", "-p",
                  std::to_string(port_)},
                 dir_ / "nats.log");
    return wait_for_port(port_, 20.0);
  }
  void stop() {
    stop_process(pid_, SIGTERM);
    pid_ = -1;
  }
  int port() const { return port_; }
  std::string url() const { return "nats://127.0.0.1:" + std::to_string(port_); }

 private:
  std::filesystem::path dir_;
  int port_ = 0;
  pid_t pid_ = -1;
};

// deploy/local-cluster.sh --replicas N --port P --dir D --world office -- OPTIONS, in the
// foreground as a user runs it; stopped with SIGTERM (which stops everything it started)
class LocalCluster {
 public:
  LocalCluster(std::filesystem::path dir, int replicas, std::vector<std::string> serve_options)
      : dir_(std::move(dir)), replicas_(replicas) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    port_ = free_port_block(replicas + 2);
    int out[2];
    if (port_ == 0 || ::pipe(out) != 0) return;
    ::setenv("PSS_BINARY", PSS_BINARY, 1);
    std::vector<std::string> args = {
        "bash",    PSS_CLUSTER_SCRIPT,         "--replicas", std::to_string(replicas),
        "--port",  std::to_string(port_),      "--dir",      dir_.string(),
        "--world", office_manifest().string(), "--"};
    args.insert(args.end(), serve_options.begin(), serve_options.end());
    pid_ = spawn(args, dir_ / "cluster.log", out[1]);
    ::close(out[1]);
    // its line "local-cluster.sh: http://..." once everything takes connections (three replicas
    // load the world at once on a loaded 2-core machine: up to two minutes)
    std::string text;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (text.find('\n') == std::string::npos && std::chrono::steady_clock::now() < deadline) {
      pollfd p{out[0], POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char c;
      if (::read(out[0], &c, 1) != 1) break;
      text += c;
    }
    ::close(out[0]);
    started_ = text.find("local-cluster.sh: http://") != std::string::npos;
  }
  ~LocalCluster() { stop_process(pid_, SIGTERM, 60.0); }
  LocalCluster(const LocalCluster&) = delete;
  LocalCluster& operator=(const LocalCluster&) = delete;

  bool started() const { return started_; }
  int port() const { return port_; }                   // nginx
  int replica_port(int k) const { return port_ + k; }  // k = 1 .. N
  int nats_port() const { return port_ + replicas_ + 1; }
  std::string nats_url() const { return "nats://127.0.0.1:" + std::to_string(nats_port()); }
  const std::filesystem::path& dir() const { return dir_; }
  pid_t script_pid() const { return pid_; }
  // the pid in D/pids/NAME.pid, or -1
  pid_t pid_of(const std::string& name) const {
    std::ifstream in(dir_ / "pids" / (name + ".pid"));
    long pid = -1;
    in >> pid;
    return static_cast<pid_t>(pid);
  }

 private:
  std::filesystem::path dir_;
  int replicas_ = 0;
  int port_ = 0;
  pid_t pid_ = -1;
  bool started_ = false;
};

}  // namespace pss::test
