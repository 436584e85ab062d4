# core: types, split records, geometry, projection (util + Eigen + JSON).
dnd_folder_sources(sources)
dnd_library(dnd_core ${sources})
target_link_libraries(dnd_core PUBLIC dnd_util Eigen3::Eigen nlohmann_json::nlohmann_json)
dnd_folder_tests(dnd_core)
dnd_folder_benchmarks(dnd_core)
