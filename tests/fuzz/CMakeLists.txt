# The fuzz targets. With PSS_FUZZ (clang) each is a libFuzzer binary (scripts/fuzz.sh runs them);
# in every other build each replays its corpus under CTest, so every input kept in
# tests/fuzz/corpus/ (the crashes found and fixed among them) is checked on every build.
set(pss_fuzz_libs_sync pss::service)
set(pss_fuzz_libs_query pss::service PkgConfig::HTTPLIB)
set(pss_fuzz_libs_ros_map pss::predictor)
set(pss_fuzz_libs_manifest pss::predictor)
foreach(t sync query ros_map manifest)
  if(PSS_FUZZ)
    add_executable(pss_fuzz_${t} ${t}_fuzz.cpp)
    target_link_options(pss_fuzz_${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(pss_fuzz_${t} ${t}_fuzz.cpp replay_main.cpp)
    add_test(NAME fuzz_corpus_${t} COMMAND pss_fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    set_tests_properties(fuzz_corpus_${t} PROPERTIES ENVIRONMENT "PSS_MODELS_DIR=${PSS_MODELS_DIR}")
  endif()
  target_link_libraries(pss_fuzz_${t} PRIVATE ${pss_fuzz_libs_${t}} pss_options)
  target_compile_definitions(pss_fuzz_${t} PRIVATE PSS_MODELS_DIR="${PSS_MODELS_DIR}")
endforeach()
