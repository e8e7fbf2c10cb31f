# Frames in (V4L2 cameras, a fake UVC device, video files, sessions), the session format, detection.
add_library(hanimcap_capture
  frame_source.cc
  fourcc.cc
  crc32c.cc
  gray_decoder.cc
  gray_encoder.cc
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
  tag_search.cc
  detect_pipeline.cc
  video_file_source.cc
  clock_alignment.cc
  v4l2_syscalls.cc
  v4l2_camera.cc
  fake_clock.cc
  fake_uvc_device.cc
  fake_frame_content.cc
  fake_device_name.cc
  frame_sync.cc)
target_include_directories(hanimcap_capture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_capture
  PUBLIC hanimcap_util Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE apriltag::apriltag PkgConfig::TURBOJPEG opencv_videoio)
