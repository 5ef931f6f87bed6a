#include "pss/renderer/scene_geometry.hpp"

#include <gtest/gtest.h>

#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

// a world of walls only, as a ROS map or a bare mesh gives
std::unique_ptr<World> walls_only() {
  TriangleMesh mesh;
  mesh.add_box({0, 0, 0}, {4, 0.1f, 2}, 0);
  mesh.add_box({0, 3, 0}, {4, 3.1f, 2}, 0);
  return std::make_unique<World>("walls", std::move(mesh),
                                 std::vector<Material>{plaster_material()},
                                 load_robot(test::models_dir() / "b21" / "b21.json"));
}

TEST(SceneGeometry, GroundPlaneOnlyWithoutAFloor) {
  EXPECT_FALSE(needs_ground_plane(*test::box_room(4, 3)));
  EXPECT_FALSE(needs_ground_plane(*World::load(test::office_manifest())));
  EXPECT_TRUE(needs_ground_plane(*walls_only()));
}

TEST(SceneGeometry, WorldTrianglesWithFlatNormalsAndColours) {
  const auto room = test::box_room(4, 3);
  const WorldGeometry g = build_world_geometry(*room);
  EXPECT_FALSE(g.ground_plane);
  ASSERT_EQ(g.vertices.size(), room->mesh().triangle_count() * 3);
  EXPECT_EQ(g.opaque_count, g.vertices.size());
  // each triangle's three vertices carry the normal of that triangle, by its winding
  for (std::size_t i = 0; i < g.vertices.size(); i += 3) {
    const Eigen::Vector3f a(g.vertices[i].position.data()), b(g.vertices[i + 1].position.data()),
        c(g.vertices[i + 2].position.data());
    const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
    for (std::size_t k = i; k < i + 3; ++k) {
      EXPECT_NEAR(Eigen::Vector3f(g.vertices[k].normal.data()).dot(n), 1.0f, 1e-5f) << i;
    }
  }
  // plaster (0.9, 0.88, 0.83 in the manifest; plaster_material() here) is opaque
  EXPECT_EQ(g.vertices.front().color[3], 255);
  // the chunks cover the opaque vertices, one after the other, each inside its box (which the
  // renderer tests against the view: a vertex outside it would be wrongly skipped)
  std::size_t next = 0;
  for (const auto& c : g.chunks) {
    EXPECT_EQ(c.first, next);
    next += c.count;
    for (std::size_t i = c.first; i < c.first + c.count; ++i)
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(g.vertices[i].position[k], c.lo[k]) << i;
        EXPECT_LE(g.vertices[i].position[k], c.hi[k]) << i;
      }
  }
  EXPECT_EQ(next, g.opaque_count);
  EXPECT_LE(g.large_first, g.chunks.size());
}

TEST(SceneGeometry, GlassComesAfterEverythingOpaque) {
  const auto office = World::load(test::office_manifest());
  const WorldGeometry g = build_world_geometry(*office);
  ASSERT_LT(g.opaque_count, g.vertices.size()) << "the office has glass";
  // cells of 4 m over the office's footprint (45 here), far fewer than a grid of 64, and the
  // chunks of large triangles (a 4 x 4 grid at most)
  EXPECT_LE(g.chunks.size(), 64u + 16u);
  EXPECT_GT(g.chunks.size(), 10u);
  for (std::size_t i = 0; i < g.vertices.size(); ++i) {
    if (i < g.opaque_count) {
      EXPECT_EQ(g.vertices[i].color[3], 255) << i;
    } else {
      EXPECT_LT(g.vertices[i].color[3], 255) << i;
    }
  }
}

TEST(SceneGeometry, ClosedOutwardMeshes) {
  TriangleMesh box;
  box.add_box({0, 0, 0}, {1, 2, 3}, 0);
  EXPECT_TRUE(is_closed_outward(box));
  // two boxes sharing a face's corners still balance
  box.add_box({1, 0, 0}, {2, 2, 3}, 0);
  EXPECT_TRUE(is_closed_outward(box));
  // wound inwards
  TriangleMesh inward = box;
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  EXPECT_FALSE(is_closed_outward(inward));
  // a face missing
  TriangleMesh open = box;
  open.triangles.pop_back();
  open.triangle_material.pop_back();
  EXPECT_FALSE(is_closed_outward(open));
  // the bundled office is built of closed boxes
  EXPECT_TRUE(build_world_geometry(*World::load(test::office_manifest())).closed);
}

TEST(SceneGeometry, GroundPlaneUnderWallsOnly) {
  const auto w = walls_only();
  const WorldGeometry g = build_world_geometry(*w);
  EXPECT_TRUE(g.ground_plane);
  EXPECT_EQ(g.vertices.size(), w->mesh().triangle_count() * 3 + 6);
  // the ground plane closes the last chunk, inside its box
  EXPECT_EQ(g.chunks.back().first + g.chunks.back().count, g.opaque_count);
  for (std::size_t i = g.opaque_count - 6; i < g.opaque_count; ++i)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(g.vertices[i].position[k], g.chunks.back().lo[k]) << i;
      EXPECT_LE(g.vertices[i].position[k], g.chunks.back().hi[k]) << i;
    }
}

TEST(SceneGeometry, RobotMeshKeepsItsMaterialColours) {
  const RobotDescription b21 = load_robot(test::models_dir() / "b21" / "b21.json");
  const auto g = build_robot_geometry(b21);
  EXPECT_TRUE(g.closed);
  const auto& v = g.vertices;
  EXPECT_EQ(v.size() % 3, 0u);
  EXPECT_GT(v.size(), 3000u);
  // b21.mtl's red base, Kd 0.72 0.07 0.06
  const bool has_red = std::any_of(v.begin(), v.end(), [](const LitVertex& x) {
    return x.color[0] == 184 && x.color[1] == 18 && x.color[2] == 15;
  });
  EXPECT_TRUE(has_red);
}

TEST(SceneGeometry, RobotWithoutMeshIsACylinder) {
  RobotDescription r;
  r.mesh.clear();
  const auto g = build_robot_geometry(r);
  EXPECT_FALSE(g.closed);
  const auto& v = g.vertices;
  EXPECT_EQ(v.size(), 24u * 9u);
  for (const auto& x : v) {
    EXPECT_LE(std::hypot(x.position[0], x.position[1]), r.radius + 1e-5);
    EXPECT_LE(x.position[2], r.height + 1e-5);
  }
}

TEST(SceneGeometry, OverlaysBecomeTriangles) {
  SceneOverlays o;
  std::vector<FlatVertex> opaque, translucent;
  build_overlay_geometry(o, opaque, translucent);
  EXPECT_TRUE(opaque.empty());
  EXPECT_TRUE(translucent.empty());

  o.laser_points = {{1, 1}, {2, 2}, {std::nan(""), 0}};  // the NaN is skipped
  o.path = {{0, 0}, {1, 0}, {1, 0}, {1, 1}};             // the repeated point is skipped
  o.sonars = {{{0, 0}, 0.0, 0.26, 2.0, 0.45}, {{0, 0}, 1.0, 0.26, INFINITY, 0.45}};  // no echo
  o.goal = Eigen::Vector2d(3, 3);
  build_overlay_geometry(o, opaque, translucent);
  // 2 cubes of 36 vertices, 2 ribbon segments of 6, a goal marker (32 ring quads, 2 boxes)
  EXPECT_EQ(opaque.size(), 2u * 36u + 2u * 6u + 32u * 6u + 2u * 36u);
  EXPECT_EQ(translucent.size(), 6u * 3u);
}

TEST(SceneGeometry, ContactShadowFadesOut) {
  const auto s = contact_shadow(0.35f);
  ASSERT_EQ(s.size(), 32u * 3u);
  EXPECT_GT(s[0].color[3], 0);
  EXPECT_EQ(s[1].color[3], 0);
  EXPECT_NEAR(std::hypot(s[1].position[0], s[1].position[1]), 0.35f, 1e-5f);
}

}  // namespace
}  // namespace pss
