// Runs the pss executable as a user would, capturing stdout, stderr and the exit code.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "test_paths.hpp"
// the worlds of test_util.hpp for the suites that build them (C++20); the ROS suites, C++17 like
// ROS 1's headers, take only the process helpers
#if __cplusplus > 201703L
#include "test_util.hpp"
#endif

namespace pss::test {

struct Run {
  int code = -1;
  std::string out;
  std::string err;
};

// `args` is appended to the binary's path as shell words (quote what needs quoting)
inline Run run_pss(const std::string& args) {
  static int counter = 0;
  const auto err_path =
      output_dir() / ("stderr_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  const std::string command = std::string(PSS_BINARY) + " " + args + " 2>" + err_path.string();
  Run r;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[65536];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.out.append(buffer, n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  std::ifstream in(err_path);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  std::filesystem::remove(err_path);
  return r;
}

// writes `text` to a file of the test output folder and returns its path
inline std::string write_file(const std::string& name, const std::string& text) {
  const auto path = output_dir() / name;
  std::ofstream(path) << text;
  return path.string();
}

// the JSON objects of a .jsonl file, blank lines skipped
inline std::vector<nlohmann::json> read_jsonl(const std::filesystem::path& p) {
  std::vector<nlohmann::json> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

// the JSON objects of a command's output, one per line
inline std::vector<nlohmann::json> lines_of(const std::string& out) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// the bundled office's manifest, as the value of --world
inline std::string office_world() {
  return office_manifest().string();
}

inline int line_count(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace pss::test
