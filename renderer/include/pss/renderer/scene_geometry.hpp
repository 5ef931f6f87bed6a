// CPU-side geometry of a frame, ready for the GPU and free of GL: the world's triangles with
// flat normals and material colours (vertices duplicated per triangle), the robot mesh in its own
// frame, contact shadows and the overlays of a Scene as unlit triangles.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pss/predictor/mesh.hpp"
#include "pss/predictor/scene.hpp"

namespace pss {

class World;
struct RobotDescription;

// A lit vertex: position, unit normal (of its triangle), colour as linear RGBA8.
struct LitVertex {
  std::array<float, 3> position;
  std::array<float, 3> normal;
  std::array<std::uint8_t, 4> color;
};

// An unlit vertex: position and colour as sRGB RGBA8 (alpha for blending).
struct FlatVertex {
  std::array<float, 3> position;
  std::array<std::uint8_t, 4> color;
};

// A run of opaque world vertices that lie close together, so that they can be drawn nearest
// first (the rasteriser then rejects hidden fragments before shading them) and skipped when
// their box lies outside the camera's view.
struct WorldChunk {
  std::size_t first = 0;  // first vertex
  std::size_t count = 0;  // vertices
  std::array<float, 3> centre{};
  std::array<float, 3> lo{}, hi{};  // the box of its vertices
};

struct WorldGeometry {
  std::vector<LitVertex> vertices;  // opaque triangles first, then translucent ones (glass)
  std::size_t opaque_count = 0;     // vertices of opaque triangles
  // the opaque vertices as chunks of a planar grid, then from `large_first` on the triangles
  // larger than a grid cell (floors, long walls) in chunks of a coarser grid, the ground plane in
  // the last: those are best drawn last, in their order
  std::vector<WorldChunk> chunks;
  std::size_t large_first = 0;
  bool ground_plane = false;  // a plane was added under a world without a floor
  bool closed = false;        // see is_closed_outward: back faces may be culled
};

struct RobotGeometry {
  std::vector<LitVertex> vertices;
  bool closed = false;
};

// True when `mesh` is made of closed surfaces wound outwards: every edge (between vertex
// positions) is walked as often one way as the other, and the enclosed volume is positive. Such
// a mesh shows no back face from outside, so the renderer culls them (half the rasterising).
bool is_closed_outward(const TriangleMesh& mesh);

// True when the world has no floor to stand on: up-facing triangles near its lowest point cover
// less than half of its footprint (ROS maps and bare meshes are walls only).
bool needs_ground_plane(const World& world);

// The world's triangles, each with its material's colour and opacity, plus a ground plane under
// worlds without a floor.
WorldGeometry build_world_geometry(const World& world);

// The robot in its own frame (origin on the floor at its centre, x forward): the mesh named by
// the description with the colours of its file's materials, or a plain cylinder of its radius
// and height when it has none. Throws pss::Error when the mesh file cannot be read.
RobotGeometry build_robot_geometry(const RobotDescription& robot);

// A soft dark disc of `radius` on the floor, darkest at its centre: the robot's contact shadow.
std::vector<FlatVertex> contact_shadow(float radius);

// The overlays as unlit triangles in world coordinates: `opaque` gets laser points, the path and
// the markers; `translucent` the sonar cones.
void build_overlay_geometry(const SceneOverlays& overlays, std::vector<FlatVertex>& opaque,
                            std::vector<FlatVertex>& translucent);

}  // namespace pss
