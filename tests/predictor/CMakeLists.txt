# tests of pss_predictor, one file per source file
pss_add_test(predictor_tests
  SOURCES
    carmen_log_test.cpp
    material_test.cpp
    dynamic_window_test.cpp
    evaluation_test.cpp
    experiment_test.cpp
    extrapolation_test.cpp
    log_import_test.cpp
    mesh_test.cpp
    mission_test.cpp
    motion_model_test.cpp
    occupancy_grid_test.cpp
    planner_cache_test.cpp
    planner_test.cpp
    pss_predictor_test.cpp
    ray_scene_test.cpp
    reference_robot_test.cpp
    robot_test.cpp
    rng_test.cpp
    ros_map_test.cpp
    sensors_test.cpp
    sync_message_test.cpp
    world_test.cpp
  LIBS pss::predictor PNG::PNG ZLIB::ZLIB
)
