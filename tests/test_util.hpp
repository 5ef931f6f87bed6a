// Shared helpers of the test suite: where the bundled models and ../shared live, small worlds
// built inline, the office and Willow loaded once, and the stamps of a list of syncs.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "pss/predictor/sync_message.hpp"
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

// the stamps of `ms`, in their order
inline std::vector<double> stamps_of(const std::vector<SyncMessage>& ms) {
  std::vector<double> out;
  for (const auto& m : ms) out.push_back(m.stamp);
  return out;
}

// The bundled office, loaded once per process (benchmarks and tests that only read it).
inline const World& office() {
  static const std::unique_ptr<World> world = World::load(office_manifest());
  return *world;
}

// The Willow Garage map of ../shared/data/willow (1165 x 945 cells at 5 cm), loaded once, or
// nullptr when that folder is absent.
inline const World* willow() {
  static const std::unique_ptr<World> world =
      willow_yaml().empty() ? nullptr : World::load(willow_yaml());
  return world.get();
}

}  // namespace pss::test
