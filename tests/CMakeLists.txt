include(GoogleTest)

# Where ../shared (the specs, the X3D schema) is; tests that need it skip when it is absent.
set(HANIMCAP_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared spec folder")

# The modules include each other only in docs/ARCHITECTURE.md's order.
add_test(NAME ModuleLayers.EveryModuleIncludesOnlyTheModulesAboveIt COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layers.sh)

# One GoogleTest executable per module; each test case becomes a ctest test.
function(hanimcap_test_suite name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    HANIMCAP_SHARED_DIR="${HANIMCAP_SHARED_DIR}"
    HANIMCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HANIMCAP_BINARY="$<TARGET_FILE:hanimcap>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_RETURN_CODE 77)
endfunction()

file(GLOB UTIL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/util/*_test.cc)
hanimcap_test_suite(util_tests SOURCES ${UTIL_TESTS} LIBS hanimcap_util)
add_dependencies(util_tests hanimcap)

file(GLOB HANIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hanim/*_test.cc)
hanimcap_test_suite(hanim_tests SOURCES ${HANIM_TESTS} LIBS hanimcap_hanim nlohmann_json::nlohmann_json)
add_dependencies(hanim_tests hanimcap)


file(GLOB CAPTURE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/capture/*_test.cc)
# The V4L2 test through real system calls serves a fake camera over FUSE: built only with libfuse3
# (and skipped at run time where FUSE cannot be mounted).
pkg_check_modules(FUSE3 IMPORTED_TARGET fuse3)
if(NOT FUSE3_FOUND)
  list(FILTER CAPTURE_TESTS EXCLUDE REGEX "/v4l2_fuse_test\\.cc$")
  message(STATUS "libfuse3 not found (apt-get install libfuse3-dev): v4l2_fuse_test is not built")
endif()
if(CAPTURE_TESTS)
  hanimcap_test_suite(capture_tests SOURCES ${CAPTURE_TESTS} LIBS hanimcap_capture hanimcap_synth)
  add_dependencies(capture_tests hanimcap)
  if(FUSE3_FOUND)
    target_sources(capture_tests PRIVATE capture/fuse_v4l2_device.cc)
    target_link_libraries(capture_tests PRIVATE PkgConfig::FUSE3)
  endif()
endif()

file(GLOB CALIB_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/calib/*_test.cc)
if(CALIB_TESTS)
  hanimcap_test_suite(calib_tests SOURCES ${CALIB_TESTS} LIBS hanimcap_calib apriltag::apriltag opencv_imgcodecs)
  add_dependencies(calib_tests hanimcap)
endif()

file(GLOB SYNTH_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/synth/*_test.cc)
if(SYNTH_TESTS)
  hanimcap_test_suite(synth_tests SOURCES ${SYNTH_TESTS}
                      LIBS hanimcap_synth apriltag::apriltag apriltag::apriltag-utils opencv_calib3d nlohmann_json::nlohmann_json)
  add_dependencies(synth_tests hanimcap)
endif()

file(GLOB SOLVE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/solve/*_test.cc)
if(SOLVE_TESTS)
  hanimcap_test_suite(solve_tests SOURCES ${SOLVE_TESTS} LIBS hanimcap_solve hanimcap_synth nlohmann_json::nlohmann_json)
  add_dependencies(solve_tests hanimcap)
endif()

file(GLOB PIPELINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/*_test.cc)
hanimcap_test_suite(pipeline_tests SOURCES ${PIPELINE_TESTS} LIBS hanimcap_pipeline nlohmann_json::nlohmann_json)
add_dependencies(pipeline_tests hanimcap)

file(GLOB REPORT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/*_test.cc)
hanimcap_test_suite(report_tests SOURCES ${REPORT_TESTS} LIBS hanimcap_report opencv_imgproc opencv_videoio
                    nlohmann_json::nlohmann_json)
add_dependencies(report_tests hanimcap)

file(GLOB BENCH_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_test.cc)
hanimcap_test_suite(bench_tests SOURCES ${BENCH_TESTS} LIBS hanimcap_bench nlohmann_json::nlohmann_json)
add_dependencies(bench_tests hanimcap)

# The command line, run as the binary.
file(GLOB TOOLS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*_test.cc)
hanimcap_test_suite(tools_tests SOURCES ${TOOLS_TESTS}
                    LIBS hanimcap_bench hanimcap_synth opencv_videoio nlohmann_json::nlohmann_json)
add_dependencies(tools_tests hanimcap)
