# reports: HTML reports and colour-mapped figures (metrics results in, HTML out).
dnd_folder_sources(sources)
if(NOT TARGET dnd_metrics)
  # The evaluation report and its parts read metrics results.
  list(FILTER sources EXCLUDE REGEX "(eval_report|report_tables|report_plots|frame_views|frame_pages|qualitative_grid)\\.cc$")
endif()
dnd_library(dnd_reports ${sources})
target_link_libraries(dnd_reports PUBLIC dnd_core_io)
if(TARGET dnd_metrics)
  target_link_libraries(dnd_reports PUBLIC dnd_metrics PRIVATE opencv_imgproc opencv_imgcodecs)
  dnd_folder_tests(dnd_reports dnd_metrics_testing)
endif()
