# The hanimcap command line: argument parsing and printing, one file per subcommand over the
# pipelines, reports and benchmarks.
add_executable(hanimcap
  main.cc
  progress.cc
  terminal_observer.cc
  cmd_bench.cc
  cmd_board.cc
  cmd_calibrate.cc
  cmd_convert.cc
  cmd_demo.cc
  cmd_detect.cc
  cmd_devices.cc
  cmd_eval.cc
  cmd_eval_rig.cc
  cmd_extract.cc
  cmd_import.cc
  cmd_info.cc
  cmd_record.cc
  cmd_render.cc
  cmd_render_board.cc
  cmd_rig.cc
  cmd_skeleton.cc
  cmd_solve.cc
  cmd_validate.cc)
target_link_libraries(hanimcap PRIVATE hanimcap_pipeline hanimcap_report hanimcap_bench opencv_videoio opencv_highgui
  opencv_imgproc CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
