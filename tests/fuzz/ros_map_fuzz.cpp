// Fuzz target: the ROS map_server loader (the .yaml and its PGM or PNG image) and the walls it
// extrudes. An input is the yaml text, a NUL byte, then the image's bytes (written as map.pgm and
// map.png beside the yaml, so either name works). Properties: a map or a pss::Error; a map's grid
// has the image's cells and a positive resolution, and its walls lie within the map.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_util.hpp"
#include "pss/predictor/ros_map.hpp"
#include "pss/predictor/types.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string_view yaml = input.substr(0, nul);
  const std::string_view image = nul == std::string_view::npos ? "" : input.substr(nul + 1);
  const auto& dir = pss::fuzz::scratch();
  pss::fuzz::write_file(dir / "map.yaml", yaml);
  pss::fuzz::write_file(dir / "map.pgm", image);
  pss::fuzz::write_file(dir / "map.png", image);
  try {
    const pss::RosMap map = pss::load_ros_map(dir / "map.yaml");
    PSS_FUZZ_CHECK(map.resolution > 0.0 && std::isfinite(map.resolution));
    PSS_FUZZ_CHECK(map.grid.width() > 0 && map.grid.height() > 0);
    const pss::TriangleMesh mesh = pss::extrude_ros_map(map);
    const double reach = std::hypot(map.grid.width(), map.grid.height()) * map.resolution + 1.0;
    for (const auto& v : mesh.vertices)
      PSS_FUZZ_CHECK(std::abs(v.x() - map.origin.x()) <= reach &&
                     std::abs(v.y() - map.origin.y()) <= reach);
  } catch (const pss::Error&) {
  }
  return 0;
}
