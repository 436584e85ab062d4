# tests/fuzz: fuzz targets of the file readers (fuzz_targets.h), their regression test (run in
# every build, so that the ASan CI build replays tests/fuzz/regressions/ without libFuzzer), and,
# with DND_FUZZ=ON (clang), one libFuzzer harness per target plus the seed-corpus writer.
set(DND_FUZZ_TARGET_NAMES
    kapture_sensors kapture_rigs kapture_trajectories kapture_records colmap_text colmap_binary
    tum_list tum_groundtruth pcd npy kapture_depth flo pgm png_gray pred_json split pack_manifest)

set(target_sources fuzz_targets.cc kapture_targets.cc colmap_tum_targets.cc array_targets.cc
    json_targets.cc)
set(reader_sources)
if(DND_FUZZ)
  # The fuzz build compiles only the readers (with core_io below them), not all of ingest/ and
  # metrics/: with coverage, ASan and UBSan the whole of them took most of an hour on 2 cores.
  list(APPEND reader_sources
       ingest/kapture/kapture_reader.cc ingest/kapture/kapture_csv.cc
       ingest/kapture/lidar_ground_truth.cc ingest/kapture/pcd_reader.cc
       ingest/kapture/person_ground_truth.cc
       ingest/colmap/colmap_model.cc ingest/tum/tum_reader.cc ingest/nyu/nyu_raw.cc
       ingest/pack/flo_io.cc metrics/prediction.cc)
  list(TRANSFORM reader_sources PREPEND ${PROJECT_SOURCE_DIR}/)
  dnd_library(dnd_fuzz_targets ${target_sources} ${reader_sources})
  find_package(PCL 1.10 REQUIRED COMPONENTS common io)
  target_include_directories(dnd_fuzz_targets SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(dnd_fuzz_targets PRIVATE ${PCL_DEFINITIONS} DND_HAVE_PCL)
  target_link_libraries(dnd_fuzz_targets PUBLIC dnd_core_io dnd_pack PRIVATE ${OpenCV_LIBS} ${PCL_LIBRARIES})
else()
  if(NOT TARGET dnd_ingest OR NOT TARGET dnd_metrics OR NOT TARGET dnd_pack)
    return()
  endif()
  dnd_library(dnd_fuzz_targets ${target_sources})
  target_link_libraries(dnd_fuzz_targets PUBLIC dnd_ingest dnd_metrics dnd_pack)
endif()

dnd_folder_tests(dnd_fuzz_targets)
if(TARGET fuzz_fuzz_regressions_test)
  string(REPLACE ";" "," target_names "${DND_FUZZ_TARGET_NAMES}")
  target_compile_definitions(fuzz_fuzz_regressions_test PRIVATE
    DND_FUZZ_TARGET_NAMES="${target_names}"
    DND_FUZZ_REGRESSIONS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
endif()

if(DND_FUZZ)
  foreach(name ${DND_FUZZ_TARGET_NAMES})
    add_executable(fuzz_${name} fuzz_main.cc)
    target_compile_definitions(fuzz_${name} PRIVATE DND_FUZZ_TARGET="${name}")
    target_link_libraries(fuzz_${name} PRIVATE dnd_fuzz_targets)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endforeach()
  add_executable(dnd_fuzz_seeds fuzz_seeds.cc)
  target_link_libraries(dnd_fuzz_seeds PRIVATE dnd_fuzz_targets)
  # Built with the fuzzer runtime's instrumentation but its own main().
  set_target_properties(dnd_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endif()
