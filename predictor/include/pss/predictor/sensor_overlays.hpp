// The sensor readings of a robot as overlays of a frame (SceneOverlays): the ideal laser hits
// and sonar cones (paper 3.4) of the world's robot at a pose, in world coordinates. `pss render
// --sensors` and the service's frames with overlays=laser,sonar draw them.
#pragma once

#include "pss/predictor/scene.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

class World;

struct SensorOverlayChoice {
  bool laser = true;
  bool sonar = true;
};

// Appends the chosen readings of one ideal scan from `pose` to `overlays`.
void add_sensor_overlays(const World& world, const Pose2& pose, SceneOverlays& overlays,
                         SensorOverlayChoice choice = {});

}  // namespace pss
