add_library(pss_predictor
  src/carmen_log.cpp
  src/dynamic_window.cpp
  src/evaluation.cpp
  src/experiment.cpp
  src/extrapolation.cpp
  src/flow_map.cpp
  src/json_util.cpp
  src/log_import.cpp
  src/material.cpp
  src/mesh.cpp
  src/mission.cpp
  src/motion_model.cpp
  src/occupancy_grid.cpp
  src/planner.cpp
  src/planner_cache.cpp
  src/predictor.cpp
  src/pss_predictor.cpp
  src/rollout_control.cpp
  src/speed_profile.cpp
  src/spread_calibration.cpp
  src/ray_scene.cpp
  src/reference_robot.cpp
  src/robot.cpp
  src/ros_map.cpp
  src/sensor_overlays.cpp
  src/sensors.cpp
  src/sync_message.cpp
  src/world.cpp
)
add_library(pss::predictor ALIAS pss_predictor)
target_include_directories(pss_predictor PUBLIC include PRIVATE src)
target_compile_definitions(pss_predictor PRIVATE PSS_MODELS_DIR="${PSS_MODELS_DIR}")
target_link_libraries(pss_predictor
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json pss_options
  PRIVATE embree assimp::assimp PNG::PNG ZLIB::ZLIB)
