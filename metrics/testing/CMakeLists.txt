# metrics/testing: synthetic evaluation data with known answers (synthetic_eval_data.h) for
# tests and `dnd bench` workloads; kept out of dnd_metrics, the production library.
dnd_library(dnd_metrics_testing synthetic_eval_data.cc)
target_link_libraries(dnd_metrics_testing PUBLIC dnd_core_io)
