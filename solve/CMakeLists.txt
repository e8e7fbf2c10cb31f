# Pose solving: observations grouped by instant, the Ceres pose solver, its initialisation, the
# triangulate-then-fit baseline, subject calibration and the accuracy metrics.
file(GLOB SOLVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(SOLVE_SOURCES)
  add_library(hanimcap_solve ${SOLVE_SOURCES})
  target_include_directories(hanimcap_solve PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(hanimcap_solve
    PUBLIC hanimcap_hanim hanimcap_calib hanimcap_capture Eigen3::Eigen Ceres::ceres
    PRIVATE opencv_calib3d)
else()
  add_library(hanimcap_solve INTERFACE)
  target_include_directories(hanimcap_solve INTERFACE ${PROJECT_SOURCE_DIR})
endif()
