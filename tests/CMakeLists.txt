find_package(GTest REQUIRED)
include(GoogleTest)

# environment every test runs with: where the bundled models and ../shared live
set(PSS_TEST_ENV "PSS_MODELS_DIR=${PSS_MODELS_DIR};PSS_SHARED_DIR=${PSS_SHARED_DIR}")

# pss_add_test(NAME [SERIAL] SOURCES... LIBS ...): a GoogleTest executable registered with CTest;
# SERIAL tests run alone (they measure latencies or load the machine)
function(pss_add_test name)
  cmake_parse_arguments(T "SERIAL" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock pss_options)
  target_compile_definitions(${name} PRIVATE
    PSS_MODELS_DIR="${PSS_MODELS_DIR}" PSS_SHARED_DIR="${PSS_SHARED_DIR}"
    PSS_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test-output")
  set(serial "")
  if(T_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} PROPERTIES ${serial} ENVIRONMENT "${PSS_TEST_ENV}"
                       DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(predictor)
add_subdirectory(renderer)
add_subdirectory(server)
add_subdirectory(bridge)
add_subdirectory(fuzz)
if(PSS_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# the install into a temporary prefix and the Debian package (cmake --install, cpack)
add_test(NAME Package.InstallAndDeb
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/package_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(Package.InstallAndDeb PROPERTIES TIMEOUT 600)

# the documentation (tests/docs): no dead relative link in README.md and docs/**/*.md (and the
# checker itself reports each kind of dead link), and the README's accuracy table as the
# scripts generated it in docs/accuracy/
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Docs.RelativeLinksResolve
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py ${PROJECT_SOURCE_DIR})
add_test(NAME Docs.LinkCheckFindsDeadLinks
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py --self-test)
add_test(NAME Docs.ReadmeAccuracyTableMatchesTheGeneratedTables
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_readme_accuracy.py
                 ${PROJECT_SOURCE_DIR})
