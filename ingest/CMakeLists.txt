# ingest: readers of raw captures (kapture, COLMAP, TUM RGB-D, NYUv2), the COLMAP driver,
# sparsification, subsets and the training-pack writer. Subfolders: kapture/, colmap/, tum/,
# nyu/, sparsify/, subset/, pack/, masks/ (COCO person masks), audit/ (ground truth against a
# synthetic oracle) (one library; sources and tests are globbed recursively).
find_package(PCL 1.10 QUIET COMPONENTS common io)
find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_library(MATIO_LIBRARY NAMES matio REQUIRED)
find_path(MATIO_INCLUDE_DIR matio.h REQUIRED)

dnd_folder_sources(sources)
if(NOT sources)
  return()
endif()
dnd_library(dnd_ingest ${sources})
# Where the TUM partition list lives (ingest/tum/lists/), for the default of `dnd ingest tum`.
target_compile_definitions(dnd_ingest PRIVATE DND_INGEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(dnd_ingest
  PUBLIC dnd_core_io dnd_pack
  PRIVATE ${OpenCV_LIBS} SQLite::SQLite3 ${HDF5_C_LIBRARIES} ${MATIO_LIBRARY})
target_include_directories(dnd_ingest SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS} ${MATIO_INCLUDE_DIR})
if(PCL_FOUND)
  target_include_directories(dnd_ingest SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(dnd_ingest PRIVATE ${PCL_LIBRARIES})
  target_compile_definitions(dnd_ingest PRIVATE ${PCL_DEFINITIONS} DND_HAVE_PCL)
endif()
# Tests may link the synthetic generator for scenes with known answers.
set(dnd_ingest_test_libs dnd_ingest)
if(TARGET dnd_synth)
  list(APPEND dnd_ingest_test_libs dnd_synth)
endif()
dnd_folder_tests(${dnd_ingest_test_libs} ${OpenCV_LIBS})
dnd_folder_benchmarks(${dnd_ingest_test_libs})
# The kapture quality test compares against the synthetic generator when it is built.
if(TARGET dnd_synth AND TARGET ingest_kapture_synth_quality_slow_test)
  target_compile_definitions(ingest_kapture_synth_quality_slow_test PRIVATE DND_HAVE_SYNTH)
endif()
# The ground-truth audit's slow test generates synthetic captures.
if(TARGET dnd_synth AND TARGET ingest_gt_audit_slow_test)
  target_compile_definitions(ingest_gt_audit_slow_test PRIVATE DND_HAVE_SYNTH)
endif()
# The NYU tests write small HDF5 (.mat v7.3) and MAT v5 files with the real layouts.
if(TARGET ingest_nyu_mat_test)
  target_include_directories(ingest_nyu_mat_test SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS} ${MATIO_INCLUDE_DIR})
  target_link_libraries(ingest_nyu_mat_test PRIVATE ${HDF5_C_LIBRARIES} ${MATIO_LIBRARY})
endif()
# The TUM end-to-end test ingests the synthetic generator's TUM output when it is built.
if(TARGET dnd_synth AND TARGET ingest_tum_synth_test)
  target_compile_definitions(ingest_tum_synth_test PRIVATE DND_HAVE_SYNTH)
endif()
# The Kinect ingest benchmark runs on the real fixture frames.
if(TARGET kinect_ingest_benchmark)
  target_compile_definitions(kinect_ingest_benchmark PRIVATE
    DND_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
endif()
# The COLMAP database test builds databases of each COLMAP schema by hand.
if(TARGET ingest_colmap_database_test)
  target_link_libraries(ingest_colmap_database_test PRIVATE SQLite::SQLite3)
endif()
