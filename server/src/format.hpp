// Numbers as the service writes them into messages, headers and metrics.
#pragma once

#include <cstdio>
#include <string>

namespace pss {

// every digit a double needs to read back the same (stamps may be Unix times)
inline std::string format_exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace pss
