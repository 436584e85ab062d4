# util: no dependencies beyond the C++ standard library and nlohmann-json (header-only; the
# system package or the vendored copy in third_party/).
dnd_folder_sources(sources)
dnd_library(dnd_util ${sources})
target_link_libraries(dnd_util PUBLIC Threads::Threads nlohmann_json::nlohmann_json)
target_compile_definitions(dnd_util PRIVATE
  DND_VERSION_STRING="${PROJECT_VERSION}" DND_GIT_HASH_STRING="${DND_GIT_HASH}")
dnd_folder_tests(dnd_util)
