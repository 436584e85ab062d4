# python: the `dnd` Python module (pybind11) in build/python, and its tests (label "python").
# Built when pybind11 and Debian's /usr/bin/python3 are there and dnd_metrics is built; not
# under sanitizers (python3 would need the sanitizer runtime preloaded).
if(NOT TARGET dnd_metrics OR DND_SANITIZE)
  return()
endif()
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "python: no pybind11 (apt-get install pybind11-dev), not building the dnd module")
  return()
endif()

# NO_EXTRAS: no LTO (a slow link) and no strip.
pybind11_add_module(dnd_python MODULE NO_EXTRAS dnd_module.cc)
set_target_properties(dnd_python PROPERTIES OUTPUT_NAME dnd
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_compile_options(dnd_python PRIVATE ${DND_WARNING_FLAGS})
target_link_libraries(dnd_python PRIVATE dnd_metrics)

if(NOT DND_BUILD_TESTS)
  return()
endif()
# Writes a small synthetic split and a prediction folder for the tests.
add_executable(dnd_python_test_data test_data_main.cc)
target_compile_options(dnd_python_test_data PRIVATE ${DND_WARNING_FLAGS})
target_link_libraries(dnd_python_test_data PRIVATE dnd_metrics_testing dnd_metrics)
set_target_properties(dnd_python_test_data PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

set(dnd_python_env
  "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
  "DND_BIN=${CMAKE_BINARY_DIR}/bin/dnd"
  "DND_PYTHON_TEST_DATA=$<TARGET_FILE:dnd_python_test_data>"
  "TMPDIR=${CMAKE_BINARY_DIR}/test_tmp/python")
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_tmp/python)
add_test(NAME python_dnd_module COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dnd_module_test.py)
set_tests_properties(python_dnd_module PROPERTIES LABELS python ENVIRONMENT "${dnd_python_env}")
# The example, on a fresh synthetic split (a few seconds: one epoch of a tiny network).
set(dnd_example_dir ${CMAKE_BINARY_DIR}/test_tmp/python/example)
add_test(NAME python_example_torch COMMAND sh -c
  "rm -rf '${dnd_example_dir}' && '$<TARGET_FILE:dnd_python_test_data>' '${dnd_example_dir}' && '${Python_EXECUTABLE}' '${PROJECT_SOURCE_DIR}/examples/python/evaluate_torch_model.py' --split '${dnd_example_dir}/split' --epochs 2")
set_tests_properties(python_example_torch PROPERTIES LABELS python ENVIRONMENT "${dnd_python_env}")
