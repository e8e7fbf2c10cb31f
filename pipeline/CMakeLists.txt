# The jobs a user runs on sessions, as a library the command line and the benchmarks call: record
# (and record while solving live), calibrate a rig, calibrate a subject and solve a session's
# motion, plan a rendered calibration session, write motion files. They print nothing: progress
# and stage lines go to the caller's pipeline::Observer.
add_library(hanimcap_pipeline
  board_session.cc
  capture_devices.cc
  live_session.cc
  live_solve.cc
  motion_files.cc
  record_session.cc
  session_calibration.cc
  predicted_sightings.cc
  session_solve.cc
  tag_detection.cc
  video_import.cc)
target_include_directories(hanimcap_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_pipeline
  PUBLIC hanimcap_util hanimcap_hanim hanimcap_capture hanimcap_calib hanimcap_solve hanimcap_synth opencv_core
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
