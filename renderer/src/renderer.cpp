#include "pss/renderer/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <map>
#include <type_traits>
#include <vector>

#include "gl_api.hpp"
#include "pss/predictor/world.hpp"
#include "pss/renderer/scene_geometry.hpp"
#include "shader_sources.hpp"

namespace pss {

namespace {

constexpr float kGhostOpacity = 0.45f;
constexpr float kShadowScale = 1.35f;  // contact shadow radius over the robot's radius
// the background where no geometry is: a light grey-blue
constexpr float kBackground[3] = {0.80f, 0.84f, 0.88f};

std::string hex(GLenum v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04x", static_cast<unsigned>(v));
  return buf;
}

GLuint compile(const GlApi& gl, GLenum type, const char* source, const char* name) {
  const GLuint s = gl.CreateShader(type);
  gl.ShaderSource(s, 1, &source, nullptr);
  gl.CompileShader(s);
  GLint ok = GL_FALSE;
  gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[1024] = {};
    gl.GetShaderInfoLog(s, sizeof log, nullptr, log);
    gl.DeleteShader(s);
    throw Error(std::string("renderer: shader ") + name + " does not compile: " + log);
  }
  return s;
}

// a linked program with its uniform locations
struct Program {
  GLuint id = 0;
  GLint view_proj = -1, model = -1, tint = -1, opacity = -1;

  void create(const GlApi& gl, const char* vert, const char* frag, const char* name) {
    const GLuint vs = compile(gl, GL_VERTEX_SHADER, vert, name);
    const GLuint fs = compile(gl, GL_FRAGMENT_SHADER, frag, name);
    id = gl.CreateProgram();
    gl.AttachShader(id, vs);
    gl.AttachShader(id, fs);
    gl.LinkProgram(id);
    gl.DeleteShader(vs);
    gl.DeleteShader(fs);
    GLint ok = GL_FALSE;
    gl.GetProgramiv(id, GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) {
      char log[1024] = {};
      gl.GetProgramInfoLog(id, sizeof log, nullptr, log);
      throw Error(std::string("renderer: program ") + name + " does not link: " + log);
    }
    view_proj = gl.GetUniformLocation(id, "u_view_proj");
    model = gl.GetUniformLocation(id, "u_model");
    tint = gl.GetUniformLocation(id, "u_tint");
    opacity = gl.GetUniformLocation(id, "u_opacity");
  }
};

// a vertex array with its buffer, in the layout of LitVertex or FlatVertex
struct Mesh {
  GLuint vao = 0, vbo = 0;
  GLsizei count = 0;
};

template <typename Vertex>
void set_layout(const GlApi& gl) {
  const auto stride = static_cast<GLsizei>(sizeof(Vertex));
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<void*>(offsetof(Vertex, position)));
  if constexpr (std::is_same_v<Vertex, LitVertex>) {
    gl.EnableVertexAttribArray(1);
    gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<void*>(offsetof(LitVertex, normal)));
    gl.EnableVertexAttribArray(2);
    gl.VertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride,
                           reinterpret_cast<void*>(offsetof(LitVertex, color)));
  } else {
    gl.EnableVertexAttribArray(1);
    gl.VertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride,
                           reinterpret_cast<void*>(offsetof(FlatVertex, color)));
  }
}

template <typename Vertex>
Mesh upload(const GlApi& gl, const std::vector<Vertex>& vertices, GLenum usage = GL_STATIC_DRAW) {
  Mesh m;
  gl.GenVertexArrays(1, &m.vao);
  gl.GenBuffers(1, &m.vbo);
  gl.BindVertexArray(m.vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, m.vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(Vertex)),
                vertices.empty() ? nullptr : vertices.data(), usage);
  set_layout<Vertex>(gl);
  gl.BindVertexArray(0);
  m.count = static_cast<GLsizei>(vertices.size());
  return m;
}

void destroy(const GlApi& gl, Mesh& m) {
  if (m.vao != 0) gl.DeleteVertexArrays(1, &m.vao);
  if (m.vbo != 0) gl.DeleteBuffers(1, &m.vbo);
  m = {};
}

Eigen::Matrix4f pose_matrix(const Pose2& p) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  const auto c = static_cast<float>(std::cos(p.theta)), s = static_cast<float>(std::sin(p.theta));
  m(0, 0) = c;
  m(0, 1) = -s;
  m(1, 0) = s;
  m(1, 1) = c;
  m(0, 3) = static_cast<float>(p.x);
  m(1, 3) = static_cast<float>(p.y);
  return m;
}

// The six planes of a camera's view volume (from its view-projection matrix, Gribb and Hartmann),
// to skip world chunks that cannot reach the image: a box wholly outside one plane draws no
// fragment, so skipping it leaves every pixel as it was.
class Frustum {
 public:
  explicit Frustum(const Eigen::Matrix4f& view_proj) {
    for (int i = 0; i < 3; ++i) {
      planes_[2 * i] = view_proj.row(3) + view_proj.row(i);
      planes_[2 * i + 1] = view_proj.row(3) - view_proj.row(i);
    }
  }
  bool may_see(const WorldChunk& c) const {
    for (const Eigen::RowVector4f& p : planes_) {
      // the corner of the box farthest along the plane's normal
      const float x = p.x() >= 0.0f ? c.hi[0] : c.lo[0];
      const float y = p.y() >= 0.0f ? c.hi[1] : c.lo[1];
      const float z = p.z() >= 0.0f ? c.hi[2] : c.lo[2];
      if (p.x() * x + p.y() * y + p.z() * z + p.w() < 0.0f) return false;
    }
    return true;
  }

 private:
  std::array<Eigen::RowVector4f, 6> planes_;
};

}  // namespace

// Everything the renderer keeps on the GPU of its context, and the passes that draw a frame with
// it (in the order draw() calls them).
struct Renderer::Gpu {
  // one world's geometry: its triangles (opaque, then translucent), its robot and that robot's
  // contact shadow
  struct WorldGpu {
    Mesh world;
    GLint opaque_count = 0;
    std::vector<WorldChunk> chunks;  // of the opaque part, those from large_first drawn last
    std::size_t large_first = 0;
    bool world_closed = false;  // back faces may be culled
    Mesh robot;
    bool robot_closed = false;
    Mesh shadow;
  };

  const GlApi& gl;
  Program lit, flat;
  std::map<const World*, WorldGpu> worlds;
  Mesh overlays;                                                // streamed per frame
  std::vector<FlatVertex> overlay_opaque, overlay_translucent;  // scratch
  std::vector<std::pair<float, std::size_t>> chunk_order;       // scratch
  // multisampled target and its single-sample resolve target
  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0;
  GLuint resolve_fbo = 0, resolve_color = 0;
  int width = 0, height = 0;
  std::vector<std::uint8_t> readback;  // bottom row first, as GL returns it

  explicit Gpu(const GlApi& api) : gl(api) {
    lit.create(gl, shader_source::lit_vert, shader_source::lit_frag, "lit");
    flat.create(gl, shader_source::flat_vert, shader_source::flat_frag, "flat");
    overlays = upload(gl, std::vector<FlatVertex>{}, GL_STREAM_DRAW);
  }

  // at process exit the GL objects go with the process: only the memory here is freed
  bool gl_alive = true;

  ~Gpu() {
    if (!gl_alive) return;
    for (auto& [w, g] : worlds) release(g);
    destroy(gl, overlays);
    release_targets();
    if (lit.id != 0) gl.DeleteProgram(lit.id);
    if (flat.id != 0) gl.DeleteProgram(flat.id);
  }

  void release(WorldGpu& g) {
    destroy(gl, g.world);
    destroy(gl, g.robot);
    destroy(gl, g.shadow);
  }

  // the world's geometry, uploaded on first use
  const WorldGpu& world_gpu(const World& world) {
    if (auto it = worlds.find(&world); it != worlds.end()) return it->second;
    const WorldGeometry geometry = build_world_geometry(world);
    WorldGpu g;
    g.world = upload(gl, geometry.vertices);
    g.opaque_count = static_cast<GLint>(geometry.opaque_count);
    g.world_closed = geometry.closed;
    g.chunks = geometry.chunks;
    g.large_first = geometry.large_first;
    const RobotGeometry robot = build_robot_geometry(world.robot());
    g.robot = upload(gl, robot.vertices);
    g.robot_closed = robot.closed;
    g.shadow = upload(gl, contact_shadow(static_cast<float>(world.robot().radius) * kShadowScale));
    return worlds.emplace(&world, g).first->second;
  }

  void release_targets() {
    if (msaa_fbo != 0) gl.DeleteFramebuffers(1, &msaa_fbo);
    if (resolve_fbo != 0) gl.DeleteFramebuffers(1, &resolve_fbo);
    const GLuint rbs[] = {msaa_color, msaa_depth, resolve_color};
    for (GLuint rb : rbs) {
      if (rb != 0) gl.DeleteRenderbuffers(1, &rb);
    }
    msaa_fbo = msaa_color = msaa_depth = resolve_fbo = resolve_color = 0;
    width = height = 0;
  }

  // (re)allocates the render targets when the image size changes
  void ensure_targets(int w, int h, int samples) {
    if (w == width && h == height) return;
    release_targets();
    gl.GenRenderbuffers(1, &msaa_color);
    gl.BindRenderbuffer(GL_RENDERBUFFER, msaa_color);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    gl.GenRenderbuffers(1, &msaa_depth);
    gl.BindRenderbuffer(GL_RENDERBUFFER, msaa_depth);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
    gl.GenFramebuffers(1, &msaa_fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth);
    const GLenum msaa_status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);

    gl.GenRenderbuffers(1, &resolve_color);
    gl.BindRenderbuffer(GL_RENDERBUFFER, resolve_color);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    gl.GenFramebuffers(1, &resolve_fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                               resolve_color);
    const GLenum resolve_status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (msaa_status != GL_FRAMEBUFFER_COMPLETE || resolve_status != GL_FRAMEBUFFER_COMPLETE) {
      release_targets();
      throw Error("renderer: cannot create a " + std::to_string(w) + " x " + std::to_string(h) +
                  " framebuffer (status " + hex(msaa_status) + ")");
    }
    width = w;
    height = h;
  }

  void draw_mesh(const Mesh& m, GLint first, GLsizei count) {
    if (count <= 0) return;
    gl.BindVertexArray(m.vao);
    gl.DrawArrays(GL_TRIANGLES, first, count);
  }

  void stream(const std::vector<FlatVertex>& vertices) {
    gl.BindVertexArray(overlays.vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, overlays.vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(FlatVertex)),
                  vertices.data(), GL_STREAM_DRAW);
    gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(vertices.size()));
  }

  // What one frame draws, and from where.
  struct Frame {
    const WorldGpu& world;
    const Scene& scene;
    const Eigen::Vector3f& eye;
    Eigen::Matrix4f view_proj;
  };

  void use_lit(const Frame& f, const Eigen::Matrix4f& model, const Eigen::Vector4f& tint,
               float opacity) {
    gl.UseProgram(lit.id);
    gl.UniformMatrix4fv(lit.view_proj, 1, GL_FALSE, f.view_proj.data());
    gl.UniformMatrix4fv(lit.model, 1, GL_FALSE, model.data());
    gl.Uniform4fv(lit.tint, 1, tint.data());
    gl.Uniform1f(lit.opacity, opacity);
  }
  void use_lit(const Frame& f) {
    use_lit(f, Eigen::Matrix4f::Identity(), Eigen::Vector4f::Zero(), 1.0f);
  }
  void use_flat(const Frame& f, const Eigen::Matrix4f& model = Eigen::Matrix4f::Identity()) {
    gl.UseProgram(flat.id);
    gl.UniformMatrix4fv(flat.view_proj, 1, GL_FALSE, f.view_proj.data());
    gl.UniformMatrix4fv(flat.model, 1, GL_FALSE, model.data());
  }

  // closed meshes show no back faces: cull them
  void cull(bool closed) {
    if (closed) {
      gl.Enable(GL_CULL_FACE);
    } else {
      gl.Disable(GL_CULL_FACE);
    }
  }

  // the multisampled target cleared to the background, the state every pass starts from
  void clear(int w, int h) {
    gl.BindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
    gl.Viewport(0, 0, w, h);
    gl.ClearColor(kBackground[0], kBackground[1], kBackground[2], 1.0f);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_BLEND);
    gl.Disable(GL_CULL_FACE);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  }

  // opaque world: the chunks in view, nearest first, the large triangles last (in their order)
  void draw_opaque_world(const Frame& f) {
    const WorldGpu& w = f.world;
    use_lit(f);
    cull(w.world_closed);
    const Frustum view(f.view_proj);
    chunk_order.clear();
    for (std::size_t i = 0; i < w.large_first; ++i) {
      if (!view.may_see(w.chunks[i])) continue;
      const Eigen::Vector3f c(w.chunks[i].centre.data());
      chunk_order.emplace_back((c - f.eye).squaredNorm(), i);
    }
    std::sort(chunk_order.begin(), chunk_order.end());
    for (std::size_t i = w.large_first; i < w.chunks.size(); ++i)
      if (view.may_see(w.chunks[i])) chunk_order.emplace_back(0.0f, i);
    for (const auto& [d, i] : chunk_order) {
      draw_mesh(w.world, static_cast<GLint>(w.chunks[i].first),
                static_cast<GLsizei>(w.chunks[i].count));
    }
    gl.Disable(GL_CULL_FACE);
  }

  // contact shadows of every robot, blended onto the floor
  void draw_shadows(const Frame& f) {
    gl.Enable(GL_BLEND);
    gl.DepthMask(GL_FALSE);
    gl.Enable(GL_POLYGON_OFFSET_FILL);
    gl.PolygonOffset(-1.0f, -2.0f);
    for (const auto& r : f.scene.robots) {
      use_flat(f, pose_matrix(r.pose));
      draw_mesh(f.world.shadow, 0, f.world.shadow.count);
    }
    gl.Disable(GL_POLYGON_OFFSET_FILL);
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_BLEND);
  }

  void draw_opaque_robots(const Frame& f) {
    cull(f.world.robot_closed);
    for (const auto& r : f.scene.robots) {
      if (r.ghost) continue;
      use_lit(f, pose_matrix(r.pose), r.tint, 1.0f);
      draw_mesh(f.world.robot, 0, f.world.robot.count);
    }
    gl.Disable(GL_CULL_FACE);
  }

  // the overlays' triangles, split into those that hide what is behind them and the translucent
  // ones; the opaque ones drawn
  void draw_opaque_overlays(const Frame& f) {
    overlay_opaque.clear();
    overlay_translucent.clear();
    if (!f.scene.overlays.empty()) {
      build_overlay_geometry(f.scene.overlays, overlay_opaque, overlay_translucent);
    }
    if (!overlay_opaque.empty()) {
      use_flat(f);
      stream(overlay_opaque);
    }
  }

  // ghosts: depth first, so that only each ghost's nearest surface is blended in
  void draw_ghosts(const Frame& f) {
    const Mesh& robot = f.world.robot;
    cull(f.world.robot_closed);
    for (const auto& r : f.scene.robots) {
      if (!r.ghost) continue;
      use_lit(f, pose_matrix(r.pose), r.tint, kGhostOpacity);
      gl.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
      draw_mesh(robot, 0, robot.count);
      gl.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
      gl.Enable(GL_BLEND);
      gl.DepthFunc(GL_LEQUAL);
      gl.DepthMask(GL_FALSE);
      draw_mesh(robot, 0, robot.count);
      gl.DepthMask(GL_TRUE);
      gl.DepthFunc(GL_LESS);
      gl.Disable(GL_BLEND);
    }
  }

  // translucent world (glass) and overlays, blended without writing depth
  void draw_translucent(const Frame& f) {
    const WorldGpu& w = f.world;
    gl.Enable(GL_BLEND);
    gl.DepthMask(GL_FALSE);
    use_lit(f);
    cull(w.world_closed);
    draw_mesh(w.world, w.opaque_count, w.world.count - w.opaque_count);
    gl.Disable(GL_CULL_FACE);
    if (!overlay_translucent.empty()) {
      use_flat(f);
      stream(overlay_translucent);
    }
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_BLEND);
    gl.BindVertexArray(0);
  }

  // the samples resolved into the single-sample target
  void resolve(int w, int h) {
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, msaa_fbo);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo);
    gl.BlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
};

Renderer::Renderer(GlBackend backend, RendererOptions options)
    : context_(GlContext::create(backend)) {
  const GlApi& gl = context_->gl();
  GLint max_samples = 1;
  gl.GetIntegerv(GL_MAX_SAMPLES, &max_samples);
  samples_ = std::clamp(options.samples, 1, std::max(1, static_cast<int>(max_samples)));
  gpu_ = std::make_unique<Gpu>(gl);
}

Renderer::~Renderer() {
  // GL objects go with a current context; at exit, with the process (see process_exiting)
  if (GlContext::process_exiting()) {
    gpu_->gl_alive = false;
    gpu_.reset();
    return;
  }
  context_->make_current();
  gpu_.reset();
}

void Renderer::forget(const World& world) {
  context_->make_current();
  if (auto it = gpu_->worlds.find(&world); it != gpu_->worlds.end()) {
    gpu_->release(it->second);
    gpu_->worlds.erase(it);
  }
}

void Renderer::draw(const World& world, const Scene& scene, const Camera& camera, int width,
                    int height) {
  check_image_size(width, height);
  context_->make_current();
  Gpu& g = *gpu_;
  const Gpu::Frame frame{g.world_gpu(world), scene, camera.eye, camera.projection * camera.view};
  g.ensure_targets(width, height, samples_);
  g.clear(width, height);
  g.draw_opaque_world(frame);
  g.draw_shadows(frame);
  g.draw_opaque_robots(frame);
  g.draw_opaque_overlays(frame);
  g.draw_ghosts(frame);
  g.draw_translucent(frame);
  g.resolve(width, height);
}

void Renderer::finish() {
  context_->make_current();
  context_->gl().Finish();
}

void Renderer::read_back(Image& out) {
  context_->make_current();
  const GlApi& gl = context_->gl();
  Gpu& g = *gpu_;
  // a frame must have been drawn
  if (g.width == 0) throw Error("renderer: read_back before draw");
  const std::size_t stride = static_cast<std::size_t>(g.width) * 3;
  g.readback.resize(stride * g.height);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, g.resolve_fbo);
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, g.width, g.height, GL_RGB, GL_UNSIGNED_BYTE, g.readback.data());
  // GL's rows run bottom to top; images run top to bottom
  if (out.width != g.width || out.height != g.height) out = Image(g.width, g.height);
  for (int y = 0; y < g.height; ++y) {
    std::memcpy(out.pixels.data() + y * stride, g.readback.data() + (g.height - 1 - y) * stride,
                stride);
  }
  if (const GLenum err = gl.GetError(); err != GL_NO_ERROR) {
    throw Error("renderer: OpenGL error " + hex(err) + " in the frame");
  }
}

Image Renderer::render(const World& world, const Scene& scene, const Camera& camera, int width,
                       int height) {
  draw(world, scene, camera, width, height);
  Image out;
  read_back(out);
  return out;
}

Image Renderer::render(const World& world, const Scene& scene, const std::string& camera, int width,
                       int height) {
  check_image_size(width, height);
  const Camera cam =
      make_camera(world, camera, focus_pose(world, scene), static_cast<double>(width) / height);
  return render(world, scene, cam, width, height);
}

Pose2 focus_pose(const World& world, const Scene& scene) {
  if (const SceneRobot* r = scene.focus()) return r->pose;
  if (world.start()) return *world.start();
  const Eigen::Vector2d c = world.area().center();
  return {c.x(), c.y(), 0.0};
}

}  // namespace pss
