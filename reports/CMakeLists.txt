# reports: HTML reports and colour-mapped figures (metrics results in, HTML out).
dnd_folder_sources(sources)
dnd_library(dnd_reports ${sources})
target_link_libraries(dnd_reports PUBLIC dnd_core_io)
if(TARGET dnd_metrics)
  target_link_libraries(dnd_reports PUBLIC dnd_metrics)
endif()
dnd_folder_tests(dnd_reports)
