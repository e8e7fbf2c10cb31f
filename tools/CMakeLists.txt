add_executable(hanimcap
  main.cc
  motion_io.cc
  cmd_skeleton.cc
  cmd_convert.cc
  cmd_validate.cc
  cmd_demo.cc
  cmd_info.cc
  cmd_extract.cc
  cmd_render.cc)
target_link_libraries(hanimcap PRIVATE hanimcap_hanim hanimcap_capture hanimcap_synth CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

# Micro-benchmarks (Google Benchmark); the headline figures go to docs/BENCHMARKS.md.
find_package(benchmark REQUIRED)
add_executable(hanimcap_microbench bench/kinematics_bench.cc)
target_link_libraries(hanimcap_microbench PRIVATE hanimcap_hanim Ceres::ceres benchmark::benchmark)
