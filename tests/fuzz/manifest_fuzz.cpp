// Fuzz target: the world manifest (world.json). An input is the manifest's text, in a folder
// beside a small box mesh (box.obj with its materials) and the bundled B21; it loads as
// `pss --world` loads it. Properties: a world or a pss::Error; a world has triangles, a grid,
// and its cameras and start pose are finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_util.hpp"
#include "pss/predictor/world.hpp"

namespace {

// a 4 m x 3 m room with 0.1 m walls, as OBJ with two materials
const char* kBoxObj = R"(mtllib box.mtl
v 0 0 0
v 4 0 0
v 4 3 0
v 0 3 0
v 0 0 1
v 4 0 1
v 4 3 1
v 0 3 1
usemtl floor
f 1 2 3
f 1 3 4
usemtl plaster
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
)";
const char* kBoxMtl = "newmtl floor\nKd 0.5 0.5 0.5\nnewmtl plaster\nKd 0.9 0.9 0.9\n";

const std::filesystem::path& folder() {
  static const std::filesystem::path dir = [] {
    const auto d = pss::fuzz::scratch() / "world";
    std::filesystem::create_directories(d);
    pss::fuzz::write_file(d / "box.obj", kBoxObj);
    pss::fuzz::write_file(d / "box.mtl", kBoxMtl);
    for (const char* name : {"b21.json", "b21.obj", "b21.mtl"})
      std::filesystem::copy_file(pss::fuzz::models_dir() / "b21" / name, d / name,
                                 std::filesystem::copy_options::overwrite_existing);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = folder() / "world.json";
  pss::fuzz::write_file(path, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    const auto world = pss::World::load(path);
    PSS_FUZZ_CHECK(!world->mesh().triangles.empty());
    PSS_FUZZ_CHECK(world->grid().width() > 0 && world->grid().height() > 0);
    for (const auto& c : world->cameras())
      PSS_FUZZ_CHECK(c.position.allFinite() && c.look_at.allFinite() && std::isfinite(c.fov_y));
    if (world->start()) PSS_FUZZ_CHECK(pss::is_finite(*world->start()));
  } catch (const pss::Error&) {
  }
  return 0;
}
