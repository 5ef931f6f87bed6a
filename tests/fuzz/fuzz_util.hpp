// What the fuzz targets share: a scratch folder of their own for inputs that must be files, and
// a check that stops the run (a finding) when a property does not hold.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace pss::fuzz {

// a folder under the temporary directory, one per process, emptied when first asked for
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    auto d = std::filesystem::path(tmp != nullptr ? tmp : "/tmp") /
             ("pss-fuzz-" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void write_file(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// where the bundled models are (the build's, or $PSS_MODELS_DIR)
inline std::filesystem::path models_dir() {
  const char* env = std::getenv("PSS_MODELS_DIR");
  return env != nullptr && *env != '\0' ? std::filesystem::path(env)
                                        : std::filesystem::path(PSS_MODELS_DIR);
}

[[noreturn]] inline void broken(const char* what) {
  std::fprintf(stderr, "property broken: %s\n", what);
  std::abort();
}
#define PSS_FUZZ_CHECK(cond)                 \
  do {                                       \
    if (!(cond)) ::pss::fuzz::broken(#cond); \
  } while (false)

}  // namespace pss::fuzz
