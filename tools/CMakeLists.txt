add_executable(hanimcap
  main.cc
  motion_io.cc
  cmd_skeleton.cc
  cmd_convert.cc
  cmd_validate.cc
  cmd_demo.cc
  cmd_info.cc
  cmd_extract.cc)
target_link_libraries(hanimcap PRIVATE hanimcap_hanim hanimcap_capture CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
