# pss_bench: every Google Benchmark of the project in one binary (see docs/benchmarks.md)
find_package(benchmark REQUIRED)
add_executable(pss_bench
  flow_map_bench.cpp
  planner_bench.cpp
  predictor_bench.cpp
  predictor_flow_bench.cpp
  renderer_bench.cpp
)
target_include_directories(pss_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pss_bench PRIVATE pss::predictor pss::renderer benchmark::benchmark pss_options)
target_compile_definitions(pss_bench PRIVATE
  PSS_MODELS_DIR="${PSS_MODELS_DIR}" PSS_SHARED_DIR="${PSS_SHARED_DIR}"
  PSS_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test-output")
