# Frames in (sessions now; V4L2 cameras and video files later) and the session format.
add_library(hanimcap_capture
  frame_source.cc
  crc32c.cc
  gray_decoder.cc
  session_format.cc
  session_writer.cc
  session_reader.cc
  session_stats.cc
  apriltag_family.cc
  tag_observation.cc
  corner_refine.cc
  tag_code.cc
  tag_detector.cc
  tag_tracker.cc
  detect_pipeline.cc
  clock_alignment.cc)
target_include_directories(hanimcap_capture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_capture
  PUBLIC hanimcap_util Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE apriltag::apriltag PkgConfig::TURBOJPEG)
