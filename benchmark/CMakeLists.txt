# benchmark: classical baselines (baselines/), `dnd bench` speed benchmarks, NumPy side by side.
dnd_folder_sources(sources)
if(NOT sources)
  return()
endif()
if(NOT "reports" IN_LIST DND_FOLDERS)
  list(FILTER sources EXCLUDE REGEX "(report_bench|experiment_report|experiment_curves)\\.cc$")
endif()
dnd_library(dnd_benchmark ${sources})
# dnd_metrics_testing: the synthetic data `dnd bench eval` and `dnd bench ipbasic` time.
target_link_libraries(dnd_benchmark PUBLIC dnd_metrics PRIVATE dnd_metrics_testing opencv_imgproc)
if("reports" IN_LIST DND_FOLDERS)
  # `dnd bench report` times the report; `dnd report --experiment` is experiment_report.cc.
  target_link_libraries(dnd_benchmark PRIVATE dnd_reports)
else()
  target_compile_definitions(dnd_benchmark PRIVATE DND_NO_REPORT_BENCH)
  set(DND_TEST_EXCLUDE_REGEX "experiment_report_test")
endif()
target_compile_definitions(dnd_benchmark PRIVATE DND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dnd_folder_tests(dnd_benchmark dnd_metrics_testing)
dnd_folder_benchmarks(dnd_benchmark)
# An experiment report (the fake run of experiment_report_test) in a real browser
# (reports/browser_check.py; skipped without chromium-headless-shell).
if(DND_BUILD_TESTS AND TARGET benchmark_experiment_report_test)
  add_test(NAME benchmark_experiment_report_browser_check
    COMMAND sh -c "\"$1\" --gtest_filter=ExperimentReport.TablesPaperRowsComparisonsPlotsAndDatasetReport >/dev/null && exec python3 \"$2\" --report \"$3\""
            sh $<TARGET_FILE:benchmark_experiment_report_test>
            ${PROJECT_SOURCE_DIR}/reports/browser_check.py
            ${CMAKE_BINARY_DIR}/test_tmp/experiment_report/report)
  set_tests_properties(benchmark_experiment_report_browser_check PROPERTIES LABELS "browser;slow"
    SKIP_RETURN_CODE 77 TIMEOUT 300 RESOURCE_LOCK benchmark_experiment_report_test)
endif()
