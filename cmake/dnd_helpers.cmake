# Helpers shared by every folder's CMakeLists.txt.

# dnd_library(NAME SOURCES... ) - a static library of project code with the project's warnings.
function(dnd_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${DND_WARNING_FLAGS})
endfunction()

# dnd_folder_sources(OUT) - the folder's (and its subfolders') *.cc files that are not tests or benchmarks.
function(dnd_folder_sources out)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  list(FILTER sources EXCLUDE REGEX "_(test|benchmark)\\.cc$")
  set(${out} ${sources} PARENT_SCOPE)
endfunction()

# dnd_folder_tests(LIBS...) - one GoogleTest executable per *_test.cc of the folder, registered
# with CTest. Files named *_slow_test.cc get the CTest label "slow".
function(dnd_folder_tests)
  if(NOT DND_BUILD_TESTS)
    return()
  endif()
  file(GLOB_RECURSE tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
  # A folder may leave out tests whose libraries this build lacks (DND_TEST_EXCLUDE_REGEX).
  if(DND_TEST_EXCLUDE_REGEX)
    list(FILTER tests EXCLUDE REGEX "${DND_TEST_EXCLUDE_REGEX}")
  endif()
  foreach(test_source ${tests})
    get_filename_component(test_name ${test_source} NAME_WE)
    get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
    set(target ${folder}_${test_name})
    add_executable(${target} ${test_source})
    target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gmock GTest::gtest_main)
    target_compile_options(${target} PRIVATE ${DND_WARNING_FLAGS})
    target_compile_definitions(${target} PRIVATE
      DND_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
      DND_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      DND_BINARY_DIR="${CMAKE_BINARY_DIR}")
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    # One label per test: the folder, or "slow" (a list of labels does not survive
    # gtest_discover_tests' property forwarding).
    set(labels ${folder})
    if(test_name MATCHES "_slow_test$")
      set(labels slow)
    endif()
    # Tests of one executable share fixture folders under their temporary directory, so they
    # never run at the same time (RESOURCE_LOCK), and each executable gets its own TMPDIR so
    # that parallel executables cannot collide either.
    set(test_tmp ${CMAKE_BINARY_DIR}/test_tmp/${target})
    file(MAKE_DIRECTORY ${test_tmp})
    # Listing the tests of a freshly linked executable loads its shared libraries cold (OpenCV,
    # OpenImageIO, PCL, VTK): that once took more than the default 5 s under parallel ctest.
    gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120
      WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
      PROPERTIES LABELS ${labels} RESOURCE_LOCK ${target} ENVIRONMENT "TMPDIR=${test_tmp}")
  endforeach()
endfunction()

# dnd_folder_benchmarks(LIBS...) - one Google Benchmark executable per *_benchmark.cc.
function(dnd_folder_benchmarks)
  if(NOT DND_BUILD_BENCHMARKS OR NOT benchmark_FOUND)
    return()
  endif()
  file(GLOB_RECURSE benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_benchmark.cc)
  foreach(bench_source ${benches})
    get_filename_component(bench_name ${bench_source} NAME_WE)
    add_executable(${bench_name} ${bench_source})
    target_link_libraries(${bench_name} PRIVATE ${ARGN} benchmark::benchmark)
    target_compile_options(${bench_name} PRIVATE ${DND_WARNING_FLAGS})
    set_target_properties(${bench_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  endforeach()
endfunction()
