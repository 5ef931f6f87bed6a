// Where the tests find the bundled models and ../shared, and write their output. C++17, so
// that the ROS tests (ROS 1's headers are C++17) can use it too.
#pragma once

#include <cstdlib>
#include <filesystem>

namespace pss::test {

inline std::filesystem::path models_dir() {
  return PSS_MODELS_DIR;
}

inline std::filesystem::path shared_dir() {
  if (const char* env = std::getenv("PSS_SHARED_DIR"); env != nullptr && *env != '\0') return env;
  return PSS_SHARED_DIR;
}

// the Willow Garage map of ../shared/data/willow, or empty when that folder is absent
inline std::filesystem::path willow_yaml() {
  const auto p = shared_dir() / "data" / "willow" / "willow.yaml";
  return std::filesystem::exists(p) ? p : std::filesystem::path{};
}

inline std::filesystem::path office_manifest() {
  return models_dir() / "office" / "world.json";
}

inline std::filesystem::path output_dir() {
  std::filesystem::path p = PSS_TEST_OUTPUT_DIR;
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace pss::test
