# metrics: depth error metrics, evaluation protocols, RESULT.json and paired comparison.
dnd_folder_sources(sources)
if(NOT sources)
  return()
endif()
dnd_library(dnd_metrics ${sources})
target_link_libraries(dnd_metrics PUBLIC dnd_core_io PRIVATE opencv_imgproc)
dnd_folder_tests(dnd_metrics)
dnd_folder_benchmarks(dnd_metrics)
