cmake_minimum_required(VERSION 3.20)
project(dnd VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DND_MODEL_ONLY "Build only util, pack, model and a dnd with train/predict/version/help (LibTorch alone)" OFF)
option(DND_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DND_WERROR "Treat compiler warnings in project code as errors" OFF)
option(DND_BUILD_TESTS "Build the GoogleTest tests" ON)
option(DND_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(DND_VENDORED_JSON "Use third_party/nlohmann_json even when the system has nlohmann-json" OFF)
# libFuzzer harnesses of the readers (tests/fuzz/; clang only; `make fuzz` configures build-fuzz).
option(DND_FUZZ "Build the libFuzzer harnesses with ASan + UBSan (clang)" OFF)
# Folders to build (all by default); a subset speeds up work on one layer, e.g. "util;core;core_io".
set(DND_FOLDERS "util;pack;core;core_io;synth;ingest;metrics;benchmark;reports;model" CACHE STRING
    "Library folders to build")

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Torch: DND_WITH_TORCH defaults to ON when LibTorch is found.
if(NOT DEFINED DND_WITH_TORCH OR DND_WITH_TORCH)
  find_package(Torch QUIET)
endif()
option(DND_WITH_TORCH "Build the LibTorch model (model/, train, predict)" ${Torch_FOUND})
if(DND_WITH_TORCH)
  if(NOT Torch_FOUND)
    find_package(Torch REQUIRED)
  endif()
  # Keep the whole binary on LibTorch's C++ ABI (a PyTorch wheel may use the old ABI).
  if(TORCH_CXX_FLAGS MATCHES "_GLIBCXX_USE_CXX11_ABI=([01])")
    add_compile_definitions(_GLIBCXX_USE_CXX11_ABI=${CMAKE_MATCH_1})
  endif()
endif()

if(DND_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(DND_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DND_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for project targets only (third-party headers are SYSTEM).
set(DND_WARNING_FLAGS -Wall -Wextra)
if(DND_WERROR)
  list(APPEND DND_WARNING_FLAGS -Werror)
endif()

execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE DND_GIT_HASH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT DND_GIT_HASH)
  set(DND_GIT_HASH "unknown")
endif()

find_package(Threads REQUIRED)

# nlohmann-json, the one JSON library (util, pack and model use it too): the system package, or
# the vendored copy of the same version (third_party/nlohmann_json/README.md).
if(NOT DND_VENDORED_JSON)
  find_package(nlohmann_json 3 QUIET)
endif()
if(NOT TARGET nlohmann_json::nlohmann_json)
  add_library(dnd_vendored_nlohmann_json INTERFACE)
  target_include_directories(dnd_vendored_nlohmann_json SYSTEM INTERFACE
    ${PROJECT_SOURCE_DIR}/third_party/nlohmann_json/include)
  add_library(nlohmann_json::nlohmann_json ALIAS dnd_vendored_nlohmann_json)
  message(STATUS "nlohmann-json: vendored copy in third_party/nlohmann_json")
endif()

if(DND_MODEL_ONLY)
  set(DND_FOLDERS "util;pack;model")
  set(DND_BUILD_BENCHMARKS OFF)
  # The tests of util, pack and model build when GoogleTest is there (a bare LibTorch machine
  # may have none).
  if(DND_BUILD_TESTS)
    find_package(GTest QUIET)
    if(NOT GTest_FOUND)
      message(STATUS "DND_MODEL_ONLY: no GoogleTest, building without tests")
      set(DND_BUILD_TESTS OFF)
    endif()
  endif()
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d video)
  find_package(OpenImageIO CONFIG REQUIRED)
  find_package(TIFF REQUIRED)
endif()

if(DND_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(DND_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
endif()

include(cmake/dnd_helpers.cmake)

# pack is below ingest and model: a folder list from before it existed (an old cache) still builds.
if(NOT "pack" IN_LIST DND_FOLDERS AND ("ingest" IN_LIST DND_FOLDERS OR "model" IN_LIST DND_FOLDERS))
  list(APPEND DND_FOLDERS pack)
endif()

# Library folders, bottom to top.
foreach(folder util pack core core_io synth ingest metrics benchmark reports)
  if(folder IN_LIST DND_FOLDERS AND EXISTS ${PROJECT_SOURCE_DIR}/${folder}/CMakeLists.txt)
    add_subdirectory(${folder})
  endif()
endforeach()
if(DND_WITH_TORCH AND "model" IN_LIST DND_FOLDERS AND EXISTS ${PROJECT_SOURCE_DIR}/model/CMakeLists.txt)
  add_subdirectory(model)
endif()
# The `dnd` Python module (when pybind11 is there).
if(NOT DND_FUZZ)
  add_subdirectory(python)
endif()
# The readers' fuzz targets and their regression test (harnesses only with DND_FUZZ).
if(DND_BUILD_TESTS OR DND_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(NOT DND_FUZZ)
  add_subdirectory(cli)
endif()
