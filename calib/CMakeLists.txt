# Cameras, rigs and (later) calibration. Ceres is public: the camera model is templated for its
# Jets, and calibration's cost functions use it. OpenCV is public for calibration's initial
# estimates (calibrateCamera, solvePnP); the tests compare the projections against it. Cairo prints
# the boards (SVG, PDF, PNG); zlib gives the PNG's resolution chunk its CRC.
add_library(hanimcap_calib
  camera.cc
  camera_lens.cc
  rig.cc
  pose_yaml.cc
  rig_formats.cc
  example_rigs.cc
  board.cc
  board_view.cc
  board_print.cc
  intrinsics.cc
  intrinsics_advice.cc
  coverage_map.cc
  rig_calibration.cc
  rig_eval.cc)
target_include_directories(hanimcap_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_calib
  PUBLIC hanimcap_util hanimcap_capture Eigen3::Eigen Ceres::ceres opencv_core opencv_calib3d
  PRIVATE opencv_imgproc opencv_imgcodecs fmt::fmt apriltag::apriltag apriltag::apriltag-utils PkgConfig::CAIRO ZLIB::ZLIB)
