// The programs the bridge tests run beside them, as separate processes: `pss serve` on a port of
// choice (so that it can be stopped and started again on the same one), a broker, `pss bridge`,
// with their output in files; and the small waits and HTTP reads the tests need. C++17, like the
// ROS tests that use it (ROS 1's message headers do not compile as C++20).
#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "server/run_process.hpp"
#include "test_paths.hpp"

// after Eigen: see sync_sender.cpp
#include <httplib.h>

namespace pss::test {

// where a child process of the running test writes: the test output folder, the file named
// after the test and `name` (tests of one suite run side by side, each in a process of its own)
inline std::filesystem::path process_file(const std::string& name, const char* suffix) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string test =
      info == nullptr ? "suite-" + std::to_string(::getpid())  // a suite's set-up: its process
                      : std::string(info->test_suite_name()) + "." + info->name();
  return output_dir() / (test + "." + name + suffix);
}

// A child process: argv[0] is the program (searched in PATH), stdout and stderr in files of
// the test output folder named after the test and `name`.
class Process {
 public:
  Process(const std::string& name, std::vector<std::string> argv,
          const std::vector<std::string>& env = {})
      : out_(process_file(name, ".out")), err_(process_file(name, ".err")) {
    // nothing of an earlier run is read as this one's
    std::filesystem::remove(out_);
    std::filesystem::remove(err_);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      std::FILE* o = std::freopen(out_.c_str(), "w", stdout);
      std::FILE* e = std::freopen(err_.c_str(), "w", stderr);
      if (o == nullptr || e == nullptr) ::_exit(126);
      for (const auto& kv : env) ::putenv(const_cast<char*>(kv.c_str()));
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
    ::setpgid(pid_, pid_);  // the child's own group from here on, whichever runs first
  }
  ~Process() { stop(SIGKILL); }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == 0) return true;
    pid_ = -1;
    exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  // sends `signal` to the process and what it started (roscore's rosmaster and rosout: its
  // process group), and reaps it; the exit status (128 + signal when killed by it)
  int stop(int signal = SIGTERM) {
    if (pid_ > 0) {
      if (::kill(-pid_, signal) != 0) ::kill(pid_, signal);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      pid_ = -1;
    }
    return exit_status_;
  }
  pid_t pid() const { return pid_; }
  std::string out() const { return read(out_); }
  std::string err() const { return read(err_); }

 private:
  static std::string read(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::filesystem::path out_, err_;
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

// whether `program` is on PATH
inline bool on_path(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

// a loopback TCP (or, with `type` SOCK_DGRAM, UDP) port nobody listens on now
inline int free_port(int type = SOCK_STREAM) {
  const int fd = ::socket(AF_INET, type, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(fd);
  return ntohs(a.sin_port);
}

// whether something accepts connections on the loopback port
inline bool listening(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return ok;
}

// polls `done` every 50 ms until it holds or `timeout_s` passed; whether it held
inline bool wait_for(const std::function<bool()>& done, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return done();
}

// GET on loopback: the body of a 200, else nothing
inline std::optional<std::string> get_text(int port, const std::string& path) {
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(30, 0);
  const auto r = c.Get(path);
  if (!r || r->status != 200) return std::nullopt;
  return r->body;
}

// the same, its body as JSON
inline std::optional<nlohmann::json> get_json(int port, const std::string& path) {
  const auto text = get_text(port, path);
  if (!text) return std::nullopt;
  return nlohmann::json::parse(*text, nullptr, false);
}

// the robot's entry of GET /api/v1/robots, or null
inline nlohmann::json robot_entry(int port, const std::string& id) {
  const auto robots = get_json(port, "/api/v1/robots");
  if (robots && robots->contains("robots"))
    for (const auto& r : (*robots)["robots"])
      if (r.value("id", "") == id) return r;
  return nullptr;
}

// `pss serve --world W --port PORT ARGS...`, ready once the port answers /healthz
inline std::unique_ptr<Process> start_serve(const std::string& name, int port,
                                            const std::vector<std::string>& args) {
  std::vector<std::string> argv = {PSS_BINARY, "serve", "--port", std::to_string(port)};
  argv.insert(argv.end(), args.begin(), args.end());
  auto p = std::make_unique<Process>(name, argv);
  wait_for([&] { return get_json(port, "/healthz").has_value() || !p->running(); }, 120.0);
  return p;
}

// `pss serve` on the office with the sync token "tok" and a UDP intake as well, on udp_port
// (free_port(SOCK_DGRAM))
inline std::unique_ptr<Process> start_udp_serve(const std::string& name, int port, int udp_port) {
  return start_serve(name, port,
                     {"--world", office_manifest().string(), "--sync-token", "tok", "--udp-port",
                      std::to_string(udp_port)});
}

// the last line of `text` that parses as a JSON object with "event": `event` ({} when none)
inline nlohmann::json last_event(const std::string& text, const std::string& event) {
  nlohmann::json found = nlohmann::json::object();
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object() && j.value("event", "") == event) found = j;
  }
  return found;
}

// the robot clock of a server started without an offset: now, in Unix seconds
inline double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace pss::test
