# Cameras, rigs and (later) calibration. Ceres is public: the camera model is templated for its
# Jets, and calibration's cost functions use it. OpenCV is public for calibration's initial
# estimates (calibrateCamera, solvePnP); the tests compare the projections against it.
add_library(hanimcap_calib
  camera.cc
  rig.cc
  example_rigs.cc)
target_include_directories(hanimcap_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_calib
  PUBLIC hanimcap_util Eigen3::Eigen Ceres::ceres opencv_core opencv_calib3d)
