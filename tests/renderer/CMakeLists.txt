# tests of pss_renderer, one file per source file; golden images under tests/goldens/<backend>/
pss_add_test(renderer_tests
  SOURCES
    camera_test.cpp
    contact_sheet_test.cpp
    gl_context_test.cpp
    image_test.cpp
    jpeg_test.cpp
    renderer_test.cpp
    scene_geometry_test.cpp
  LIBS pss::renderer nlohmann_json::nlohmann_json
)
target_compile_definitions(renderer_tests PRIVATE PSS_GOLDENS_DIR="${PROJECT_SOURCE_DIR}/tests/goldens")
