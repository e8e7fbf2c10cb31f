# What a person looks at to judge a job: the calibration and solve reports (HTML with inline SVG
# charts, overlay stills and videos) and the live preview, drawn from the pipelines' results.
add_library(hanimcap_report
  calibration_report.cc
  detection_overlay.cc
  live_preview.cc
  pose_overlay.cc
  solve_report.cc
  svg_chart.cc)
target_include_directories(hanimcap_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_report
  PUBLIC hanimcap_pipeline opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio fmt::fmt nlohmann_json::nlohmann_json)
