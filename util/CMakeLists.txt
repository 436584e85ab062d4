# util: no dependencies beyond the C++ standard library.
dnd_folder_sources(sources)
dnd_library(dnd_util ${sources})
target_link_libraries(dnd_util PUBLIC Threads::Threads)
target_compile_definitions(dnd_util PRIVATE
  DND_VERSION_STRING="${PROJECT_VERSION}" DND_GIT_HASH_STRING="${DND_GIT_HASH}")
dnd_folder_tests(dnd_util)
