# benchmark: classical baselines (baselines/), `dnd bench` speed benchmarks, NumPy side by side.
dnd_folder_sources(sources)
if(NOT sources)
  return()
endif()
dnd_library(dnd_benchmark ${sources})
# dnd_metrics_testing: the synthetic data `dnd bench eval` and `dnd bench ipbasic` time.
target_link_libraries(dnd_benchmark PUBLIC dnd_metrics PRIVATE dnd_metrics_testing opencv_imgproc)
target_compile_definitions(dnd_benchmark PRIVATE DND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dnd_folder_tests(dnd_benchmark dnd_metrics_testing)
dnd_folder_benchmarks(dnd_benchmark)
