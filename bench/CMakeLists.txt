# What `hanimcap bench` measures, and the peers it is measured against in the same run (apriltag and
# OpenCV ArUco detection, OpenCV chessboard calibration, mrcal), a library so that the tests can
# check its parts (scoring, the peers' corner orders).

# The mrcal peer's python script is compiled in as a string, so that the binary needs no source tree.
file(READ mrcal_peer.py HANIMCAP_MRCAL_PEER_PY)
configure_file(mrcal_peer_script.cc.in mrcal_peer_script.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS mrcal_peer.py)

add_library(hanimcap_bench
  bench_session.cc
  calibration_bench.cc
  detection_bench.cc
  mrcal_peer.cc
  opencv_chessboard.cc
  record_bench.cc
  solve_bench.cc
  ${CMAKE_CURRENT_BINARY_DIR}/mrcal_peer_script.cc)
target_include_directories(hanimcap_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_bench
  PUBLIC hanimcap_pipeline
  PRIVATE apriltag::apriltag opencv_aruco opencv_calib3d opencv_imgproc opencv_videoio nlohmann_json::nlohmann_json
          fmt::fmt)

# Micro-benchmarks (Google Benchmark); the headline figures go to docs/BENCHMARKS.md.
find_package(benchmark REQUIRED)
add_executable(hanimcap_microbench kinematics_microbench.cc)
target_link_libraries(hanimcap_microbench PRIVATE hanimcap_hanim Ceres::ceres benchmark::benchmark)
