// pss render: one off-screen image of the world's robot at a pose, with optional ghosts of other
// poses and the robot's simulated sensor readings drawn over the world.
#include <filesystem>
#include <iostream>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/scene.hpp"
#include "pss/predictor/sensor_overlays.hpp"
#include "pss/predictor/world.hpp"
#include "pss/renderer/camera.hpp"
#include "pss/renderer/image.hpp"
#include "pss/renderer/renderer.hpp"

namespace pss::cli {

int run_render(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"pose", "X,Y,THETA", "robot pose in the world (m, m, rad)"},
      {"camera", "NAME",
       "a named camera of the world, follow, top or onboard (default: the world's first camera, "
       "else follow)"},
      {"width", "N", "image width in pixels, 1..4096 (default 640)"},
      {"height", "N", "image height in pixels, 1..4096 (default 480)"},
      {"ghost", "X,Y,THETA", "also draw a semi-transparent robot at this pose (repeatable)", true},
      {"sensors", "", "draw the robot's ideal laser hits and sonar cones"},
      {"gl", "osmesa|egl", "OpenGL backend (default: $PSS_GL, else osmesa)"},
      {"out", "F.png", "where to write the PNG"},
  };
  prepend_world_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage("render",
                       "--world W --pose X,Y,THETA [--camera C] [--width 640 --height 480] "
                       "[--ghost X,Y,THETA ...] [--sensors] [--gl osmesa|egl] --out F.png",
                       "Renders the world's robot at a pose off-screen and writes a PNG.", specs);
    return 0;
  }

  // everything that needs no world or GL first, so bad input fails fast
  const Pose2 pose = parse_pose(args.string("pose"), "--pose");
  std::vector<Pose2> ghosts;
  for (const auto& g : args.all("ghost")) ghosts.push_back(parse_pose(g, "--ghost"));
  const int width = static_cast<int>(args.integer_or("width", 640, 1, kMaxImageSize));
  const int height = static_cast<int>(args.integer_or("height", 480, 1, kMaxImageSize));
  const GlBackend backend =
      args.has("gl") ? parse_gl_backend(args.string("gl")) : gl_backend_from_env(GlBackend::osmesa);
  const std::filesystem::path out = args.string("out");
  const std::filesystem::path dir = out.has_parent_path() ? out.parent_path() : ".";
  if (!std::filesystem::is_directory(dir)) {
    throw Error("--out: directory '" + dir.string() + "' does not exist");
  }

  // the world, the camera and the scene
  const auto world = load_world(args);
  const std::string camera = args.string_or("camera", default_camera(*world));
  const Camera cam = make_camera(*world, camera, pose, static_cast<double>(width) / height);
  Scene scene;
  scene.robots.push_back({pose, Eigen::Vector4f(1, 1, 1, 0), false, "robot"});
  for (std::size_t i = 0; i < ghosts.size(); ++i) scene.robots.push_back(ghost_robot(ghosts[i], i));
  if (args.flag("sensors")) add_sensor_overlays(*world, pose, scene.overlays);

  // draw and write
  Renderer renderer(backend);
  write_png(out, renderer.render(*world, scene, cam, width, height));
  return 0;
}

}  // namespace pss::cli
