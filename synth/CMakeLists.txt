add_library(hanimcap_synth INTERFACE)
target_include_directories(hanimcap_synth INTERFACE ${PROJECT_SOURCE_DIR})
