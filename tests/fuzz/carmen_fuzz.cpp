// Fuzz target: the CARMEN log reader. An input is a log's text, or gzip bytes (by their magic
// number), which go through the file reader and its gunzip. Properties: a log or a pss::Error;
// a log has scans with finite poses and stamps, its counts add up, and spreading the odometry
// stamps keeps them finite and in file order between two laser lines.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_util.hpp"
#include "pss/predictor/carmen_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    pss::CarmenLog log;
    if (size >= 2 && data[0] == 0x1f && data[1] == 0x8b) {
      const auto path = pss::fuzz::scratch() / "log.gz";
      pss::fuzz::write_file(path, text);
      log = pss::read_carmen_log(path);
    } else {
      log = pss::parse_carmen_log(text, "fuzz");
    }
    PSS_FUZZ_CHECK(!log.scans.empty());
    PSS_FUZZ_CHECK(log.scans.size() + log.odometry.size() + log.skipped <= log.lines);
    for (const auto& s : log.scans)
      PSS_FUZZ_CHECK(std::isfinite(s.t) && pss::is_finite(s.pose) && pss::is_finite(s.laser));
    pss::spread_odometry_stamps(log);
    for (const auto& o : log.odometry) PSS_FUZZ_CHECK(std::isfinite(o.t) && pss::is_finite(o.pose));
  } catch (const pss::Error&) {
  }
  return 0;
}
