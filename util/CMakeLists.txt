# Small pieces every module shares: thread CPU time, file-format errors, option checks, atomic file
# writes, XML escaping, the YAML reader, the version.
configure_file(version.cc.in ${CMAKE_CURRENT_BINARY_DIR}/version.cc @ONLY)
add_library(hanimcap_util cpu_time.cc format_error.cc text_file.cc xml.cc yaml_reader.cc
                          ${CMAKE_CURRENT_BINARY_DIR}/version.cc)
target_include_directories(hanimcap_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_util PUBLIC Eigen3::Eigen yaml-cpp)
