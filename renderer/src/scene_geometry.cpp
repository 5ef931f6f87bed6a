#include "pss/renderer/scene_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "pss/predictor/mesh.hpp"
#include "pss/predictor/robot.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

namespace {

std::uint8_t to_byte(float v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

std::array<std::uint8_t, 4> rgba(const Eigen::Vector3f& c, float a) {
  return {to_byte(c.x()), to_byte(c.y()), to_byte(c.z()), to_byte(a)};
}

// appends the triangles of `mesh` with flat normals, coloured by `color_of(triangle)`
template <typename ColorOf>
void append_flat(const TriangleMesh& mesh, std::uint32_t t, ColorOf color_of,
                 std::vector<LitVertex>& out) {
  const Eigen::Vector3f n = mesh.normal(t);
  const auto c = color_of(t);
  for (std::uint32_t v : mesh.triangles[t]) {
    const Eigen::Vector3f& p = mesh.vertices[v];
    out.push_back({{p.x(), p.y(), p.z()}, {n.x(), n.y(), n.z()}, c});
  }
}

void flat_triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                   std::array<std::uint8_t, 4> color, std::vector<FlatVertex>& out) {
  out.push_back({{a.x(), a.y(), a.z()}, color});
  out.push_back({{b.x(), b.y(), b.z()}, color});
  out.push_back({{c.x(), c.y(), c.z()}, color});
}

// an axis-aligned box, all faces one colour
void flat_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
              std::array<std::uint8_t, 4> color, std::vector<FlatVertex>& out) {
  TriangleMesh box;
  box.add_box(lo, hi, 0);
  for (const auto& t : box.triangles) {
    flat_triangle(box.vertices[t[0]], box.vertices[t[1]], box.vertices[t[2]], color, out);
  }
}

// a flat ring (inner radius 0: a disc) around `c` at height z
void flat_ring(const Eigen::Vector2d& c, float inner, float outer, float z,
               std::array<std::uint8_t, 4> color, std::vector<FlatVertex>& out) {
  constexpr int kSegments = 32;
  for (int i = 0; i < kSegments; ++i) {
    const float a0 = 2.0f * std::numbers::pi_v<float> * i / kSegments;
    const float a1 = 2.0f * std::numbers::pi_v<float> * (i + 1) / kSegments;
    const Eigen::Vector3f centre(static_cast<float>(c.x()), static_cast<float>(c.y()), z);
    const Eigen::Vector3f d0(std::cos(a0), std::sin(a0), 0.0f),
        d1(std::cos(a1), std::sin(a1), 0.0f);
    flat_triangle(centre + d0 * inner, centre + d0 * outer, centre + d1 * outer, color, out);
    if (inner > 0.0f)
      flat_triangle(centre + d0 * inner, centre + d1 * outer, centre + d1 * inner, color, out);
  }
}

// a marker: a ring on the floor and a square pole of `height`
void marker(const Eigen::Vector2d& at, float radius, float height,
            std::array<std::uint8_t, 4> color, std::vector<FlatVertex>& out) {
  flat_ring(at, radius * 0.6f, radius, 0.012f, color, out);
  const Eigen::Vector3f c(static_cast<float>(at.x()), static_cast<float>(at.y()), 0.0f);
  const float w = 0.025f;
  flat_box(c + Eigen::Vector3f(-w, -w, 0.0f), c + Eigen::Vector3f(w, w, height), color, out);
  flat_box(c + Eigen::Vector3f(-2 * w, -2 * w, height),
           c + Eigen::Vector3f(2 * w, 2 * w, height + 4 * w), color, out);
}

constexpr float kGroundMargin = 2.0f;  // metres of ground plane beyond the world's footprint
constexpr float kChunkSize = 4.0f;     // metres: the smallest grid cell of world chunks
// the grid (per axis) of the chunks of large triangles: coarse, as each such triangle reaches
// beyond its cell
constexpr std::size_t kLargeCells = 4;

}  // namespace

bool is_closed_outward(const TriangleMesh& mesh) {
  // weld vertices by position: files often repeat a corner per face
  std::map<std::array<float, 3>, std::uint32_t> ids;
  std::vector<std::uint32_t> id(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f& v = mesh.vertices[i];
    id[i] = ids.emplace(std::array<float, 3>{v.x(), v.y(), v.z()},
                        static_cast<std::uint32_t>(ids.size()))
                .first->second;
  }
  // each undirected edge: +1 when walked from its lower id, -1 when walked the other way
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> balance;
  double volume = 0.0;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = id[t[k]], b = id[t[(k + 1) % 3]];
      if (a < b) {
        ++balance[{a, b}];
      } else if (b < a) {
        --balance[{b, a}];
      }
    }
    const Eigen::Vector3d p0 = mesh.vertices[t[0]].cast<double>();
    volume += p0.dot(mesh.vertices[t[1]].cast<double>().cross(mesh.vertices[t[2]].cast<double>()));
  }
  for (const auto& [edge, n] : balance) {
    if (n != 0) return false;
  }
  return volume > 0.0;
}

bool needs_ground_plane(const World& world) {
  const TriangleMesh& mesh = world.mesh();
  const Eigen::AlignedBox3f b = world.bounds();
  const double footprint = static_cast<double>(b.sizes().x()) * b.sizes().y();
  if (footprint <= 0.0) return true;
  // the area of up-facing triangles within 10 cm of the lowest point
  double floor_area = 0.0;
  for (std::uint32_t t = 0; t < mesh.triangle_count(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3f& a = mesh.vertices[tri[0]];
    const Eigen::Vector3f n = (mesh.vertices[tri[1]] - a).cross(mesh.vertices[tri[2]] - a);
    const float len = n.norm();
    if (len <= 0.0f || n.z() < 0.9f * len) continue;
    if (a.z() > b.min().z() + 0.1f) continue;
    floor_area += 0.5 * len;
  }
  return floor_area < 0.5 * footprint;
}

WorldGeometry build_world_geometry(const World& world) {
  const TriangleMesh& mesh = world.mesh();
  const auto& materials = world.materials();
  const Material fallback = plaster_material();
  const auto material = [&](std::uint32_t t) -> const Material& {
    const std::uint32_t m = t < mesh.triangle_material.size() ? mesh.triangle_material[t] : 0;
    return m < materials.size() ? materials[m] : fallback;
  };
  const auto color_of = [&](std::uint32_t t) {
    const Material& m = material(t);
    return rgba(m.color, m.opacity);
  };

  // opaque triangles by grid cell of their centre (at most about 64 cells), those larger than a
  // cell apart; translucent triangles after all of them
  const Eigen::AlignedBox3f b = world.bounds();
  const float cell = std::max(kChunkSize, std::sqrt(b.sizes().x() * b.sizes().y() / 64.0f));
  const int nx = std::max(1, static_cast<int>(std::ceil(b.sizes().x() / cell)));
  const int ny = std::max(1, static_cast<int>(std::ceil(b.sizes().y() / cell)));
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx) * ny);
  // the large ones by a grid of kLargeCells x kLargeCells cells (of their centres)
  std::vector<std::vector<std::uint32_t>> large(kLargeCells * kLargeCells);
  std::vector<std::uint32_t> translucent;
  for (std::uint32_t t = 0; t < mesh.triangle_count(); ++t) {
    if (material(t).opacity < 0.999f) {
      translucent.push_back(t);
      continue;
    }
    Eigen::AlignedBox3f tb;
    for (std::uint32_t v : mesh.triangles[t]) tb.extend(mesh.vertices[v]);
    const Eigen::Vector3f c = tb.center() - b.min();
    if (tb.sizes().x() > cell || tb.sizes().y() > cell) {
      const auto at = [&](float u, float size) {
        return std::clamp(static_cast<int>(u / std::max(size, 1e-6f) * kLargeCells), 0,
                          static_cast<int>(kLargeCells) - 1);
      };
      large[static_cast<std::size_t>(at(c.y(), b.sizes().y())) * kLargeCells +
            static_cast<std::size_t>(at(c.x(), b.sizes().x()))]
          .push_back(t);
      continue;
    }
    const int ix = std::clamp(static_cast<int>(c.x() / cell), 0, nx - 1);
    const int iy = std::clamp(static_cast<int>(c.y() / cell), 0, ny - 1);
    cells[static_cast<std::size_t>(iy) * nx + ix].push_back(t);
  }

  WorldGeometry g;
  g.vertices.reserve(mesh.triangle_count() * 3 + 6);
  // appends `triangles` as one chunk
  const auto add_chunk = [&](const std::vector<std::uint32_t>& triangles) {
    WorldChunk chunk;
    chunk.first = g.vertices.size();
    for (std::uint32_t t : triangles) append_flat(mesh, t, color_of, g.vertices);
    chunk.count = g.vertices.size() - chunk.first;
    Eigen::AlignedBox3f cb;
    for (std::size_t i = chunk.first; i < g.vertices.size(); ++i) {
      cb.extend(Eigen::Vector3f(g.vertices[i].position.data()));
    }
    if (!cb.isEmpty()) {
      chunk.centre = {cb.center().x(), cb.center().y(), cb.center().z()};
      chunk.lo = {cb.min().x(), cb.min().y(), cb.min().z()};
      chunk.hi = {cb.max().x(), cb.max().y(), cb.max().z()};
    }
    g.chunks.push_back(chunk);
  };
  for (const auto& c : cells) {
    if (!c.empty()) add_chunk(c);
  }
  g.large_first = g.chunks.size();
  for (const auto& c : large) {
    if (!c.empty()) add_chunk(c);
  }
  if (g.chunks.size() == g.large_first) add_chunk({});  // the ground plane's, when it has one

  // a ground plane just below the lowest point, for worlds without a floor, in the last chunk
  g.ground_plane = needs_ground_plane(world);
  if (g.ground_plane) {
    const float z = b.min().z() - 0.002f;
    const float x0 = b.min().x() - kGroundMargin, x1 = b.max().x() + kGroundMargin;
    const float y0 = b.min().y() - kGroundMargin, y1 = b.max().y() + kGroundMargin;
    const std::array<std::uint8_t, 4> c = rgba(Eigen::Vector3f(0.52f, 0.50f, 0.46f), 1.0f);
    const std::array<float, 3> up = {0.0f, 0.0f, 1.0f};
    for (const auto& [x, y] :
         {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}}) {
      g.vertices.push_back({{x, y, z}, up, c});
    }
    WorldChunk& last = g.chunks.back();
    last.count += 6;
    last.lo = {std::min(last.lo[0], x0), std::min(last.lo[1], y0), std::min(last.lo[2], z)};
    last.hi = {std::max(last.hi[0], x1), std::max(last.hi[1], y1), std::max(last.hi[2], z)};
    if (last.count == 6) last.lo = {x0, y0, z}, last.hi = {x1, y1, z};
  }
  g.opaque_count = g.vertices.size();
  for (std::uint32_t t : translucent) append_flat(mesh, t, color_of, g.vertices);
  g.closed = is_closed_outward(mesh);
  return g;
}

RobotGeometry build_robot_geometry(const RobotDescription& robot) {
  RobotGeometry g;
  std::vector<LitVertex>& out = g.vertices;
  // the robot's own mesh, coloured by its file's materials
  if (!robot.mesh.empty()) {
    const LoadedMesh loaded = load_mesh(robot.mesh);
    const auto color_of = [&](std::uint32_t t) {
      const std::uint32_t m = loaded.mesh.triangle_material[t];
      const Eigen::Vector3f c = m < loaded.material_colors.size()
                                    ? loaded.material_colors[m]
                                    : Eigen::Vector3f(0.8f, 0.8f, 0.8f);
      return rgba(c, 1.0f);
    };
    out.reserve(loaded.mesh.triangle_count() * 3);
    for (std::uint32_t t = 0; t < loaded.mesh.triangle_count(); ++t) {
      append_flat(loaded.mesh, t, color_of, out);
    }
    g.closed = is_closed_outward(loaded.mesh);
    return g;
  }
  // no mesh: a cylinder of the footprint radius and the robot's height, with a dark top
  constexpr int kSides = 24;
  const auto r = static_cast<float>(robot.radius);
  const auto h = static_cast<float>(robot.height);
  const auto side = rgba(Eigen::Vector3f(0.72f, 0.07f, 0.06f), 1.0f);
  const auto top = rgba(Eigen::Vector3f(0.09f, 0.09f, 0.1f), 1.0f);
  for (int i = 0; i < kSides; ++i) {
    const float a0 = 2.0f * std::numbers::pi_v<float> * i / kSides;
    const float a1 = 2.0f * std::numbers::pi_v<float> * (i + 1) / kSides;
    const float am = 0.5f * (a0 + a1);
    const float c0 = std::cos(a0) * r, s0 = std::sin(a0) * r, c1 = std::cos(a1) * r,
                s1 = std::sin(a1) * r;
    const std::array<float, 3> n = {std::cos(am), std::sin(am), 0.0f};
    out.push_back({{c0, s0, 0.0f}, n, side});
    out.push_back({{c1, s1, 0.0f}, n, side});
    out.push_back({{c1, s1, h}, n, side});
    out.push_back({{c0, s0, 0.0f}, n, side});
    out.push_back({{c1, s1, h}, n, side});
    out.push_back({{c0, s0, h}, n, side});
    out.push_back({{0.0f, 0.0f, h}, {0.0f, 0.0f, 1.0f}, top});
    out.push_back({{c0, s0, h}, {0.0f, 0.0f, 1.0f}, top});
    out.push_back({{c1, s1, h}, {0.0f, 0.0f, 1.0f}, top});
  }
  return g;  // open at the bottom: not closed
}

std::vector<FlatVertex> contact_shadow(float radius) {
  constexpr int kSegments = 32;
  constexpr float kZ = 0.004f;  // just above the floor
  const std::array<std::uint8_t, 4> centre = {0, 0, 0, 120}, rim = {0, 0, 0, 0};
  std::vector<FlatVertex> out;
  for (int i = 0; i < kSegments; ++i) {
    const float a0 = 2.0f * std::numbers::pi_v<float> * i / kSegments;
    const float a1 = 2.0f * std::numbers::pi_v<float> * (i + 1) / kSegments;
    out.push_back({{0.0f, 0.0f, kZ}, centre});
    out.push_back({{std::cos(a0) * radius, std::sin(a0) * radius, kZ}, rim});
    out.push_back({{std::cos(a1) * radius, std::sin(a1) * radius, kZ}, rim});
  }
  return out;
}

void build_overlay_geometry(const SceneOverlays& overlays, std::vector<FlatVertex>& opaque,
                            std::vector<FlatVertex>& translucent) {
  // laser hits: small red cubes at the laser's height
  const std::array<std::uint8_t, 4> laser = {235, 40, 30, 255};
  const float lz = static_cast<float>(overlays.laser_z), s = 0.025f;
  for (const auto& p : overlays.laser_points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3f c(static_cast<float>(p.x()), static_cast<float>(p.y()), lz);
    flat_box(c - Eigen::Vector3f(s, s, s), c + Eigen::Vector3f(s, s, s), laser, opaque);
  }
  // the planned path: a blue ribbon just above the floor
  const std::array<std::uint8_t, 4> path = {30, 110, 240, 255};
  const float pz = 0.01f, half = 0.035f;
  for (std::size_t i = 1; i < overlays.path.size(); ++i) {
    const Eigen::Vector2f a = overlays.path[i - 1].cast<float>(),
                          b = overlays.path[i].cast<float>();
    const Eigen::Vector2f d = b - a;
    if (!a.allFinite() || !b.allFinite() || d.squaredNorm() < 1e-12f) continue;
    const Eigen::Vector2f n = Eigen::Vector2f(-d.y(), d.x()).normalized() * half;
    const Eigen::Vector3f a0(a.x() - n.x(), a.y() - n.y(), pz),
        a1(a.x() + n.x(), a.y() + n.y(), pz);
    const Eigen::Vector3f b0(b.x() - n.x(), b.y() - n.y(), pz),
        b1(b.x() + n.x(), b.y() + n.y(), pz);
    flat_triangle(a0, b0, b1, path, opaque);
    flat_triangle(a0, b1, a1, path, opaque);
  }
  // the intermediate target (orange) and the goal (green)
  if (overlays.target && overlays.target->allFinite()) {
    marker(*overlays.target, 0.18f, 0.5f, {250, 150, 20, 255}, opaque);
  }
  if (overlays.goal && overlays.goal->allFinite()) {
    marker(*overlays.goal, 0.3f, 1.0f, {40, 190, 70, 255}, opaque);
  }
  // sonar cones: translucent green wedges out to the echo
  const std::array<std::uint8_t, 4> sonar = {60, 200, 90, 50};
  for (const auto& cone : overlays.sonars) {
    if (!std::isfinite(cone.range) || cone.range <= 0.0 || !cone.origin.allFinite()) continue;
    constexpr int kSteps = 6;
    const float z = static_cast<float>(cone.z);
    const Eigen::Vector3f o(static_cast<float>(cone.origin.x()),
                            static_cast<float>(cone.origin.y()), z);
    for (int i = 0; i < kSteps; ++i) {
      const double a0 = cone.heading - 0.5 * cone.opening + cone.opening * i / kSteps;
      const double a1 = cone.heading - 0.5 * cone.opening + cone.opening * (i + 1) / kSteps;
      const auto r = static_cast<float>(cone.range);
      const Eigen::Vector3f p0 = o + r * Eigen::Vector3f(static_cast<float>(std::cos(a0)),
                                                         static_cast<float>(std::sin(a0)), 0.0f);
      const Eigen::Vector3f p1 = o + r * Eigen::Vector3f(static_cast<float>(std::cos(a1)),
                                                         static_cast<float>(std::sin(a1)), 0.0f);
      flat_triangle(o, p0, p1, sonar, translucent);
    }
  }
}

}  // namespace pss
