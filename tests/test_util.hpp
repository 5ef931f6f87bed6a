// Shared helpers of the test suite: where the bundled models and ../shared live, and small
// worlds built inline.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "pss/predictor/world.hpp"
#include "test_paths.hpp"

namespace pss::test {

// A closed rectangular room [0, sx] x [0, sy], walls of `thickness` outside it, `height` tall,
// on a floor slab just below z = 0; materials: 0 walls (plaster), 1 floor. The B21 drives in it.
inline std::unique_ptr<World> box_room(float sx, float sy, float height = 2.0f,
                                       float thickness = 0.1f) {
  TriangleMesh mesh;
  const float t = thickness;
  mesh.add_box({-t, -t, 0}, {sx + t, 0, height}, 0);       // south wall
  mesh.add_box({-t, sy, 0}, {sx + t, sy + t, height}, 0);  // north wall
  mesh.add_box({-t, 0, 0}, {0, sy, height}, 0);            // west wall
  mesh.add_box({sx, 0, 0}, {sx + t, sy, height}, 0);       // east wall
  mesh.add_box({-t, -t, -0.05f}, {sx + t, sy + t, 0}, 1);  // floor
  Material floor = plaster_material();
  floor.name = "floor";
  return std::make_unique<World>("box", std::move(mesh),
                                 std::vector<Material>{plaster_material(), floor},
                                 load_robot(models_dir() / "b21" / "b21.json"));
}

}  // namespace pss::test
