add_library(hanimcap_solve INTERFACE)
target_include_directories(hanimcap_solve INTERFACE ${PROJECT_SOURCE_DIR})
