# core_io: image and depth I/O (OpenImageIO, libtiff, OpenCV), split validation.
dnd_folder_sources(sources)
dnd_library(dnd_core_io ${sources})
target_link_libraries(dnd_core_io PUBLIC dnd_core opencv_core PRIVATE opencv_imgcodecs opencv_imgproc OpenImageIO::OpenImageIO TIFF::TIFF)
target_include_directories(dnd_core_io SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
dnd_folder_tests(dnd_core_io)
dnd_folder_benchmarks(dnd_core_io)
# libdeflate (Debian libdeflate-dev): the greyscale PNG fast path (core_io/png_gray.h).
find_path(DND_LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
find_library(DND_LIBDEFLATE_LIBRARY NAMES deflate REQUIRED)
target_include_directories(dnd_core_io SYSTEM PRIVATE ${DND_LIBDEFLATE_INCLUDE_DIR})
target_link_libraries(dnd_core_io PRIVATE ${DND_LIBDEFLATE_LIBRARY})
if(TARGET core_io_png_gray_test)
  # The test writes its PNGs with zlib, independently of libdeflate.
  find_package(ZLIB REQUIRED)
  target_link_libraries(core_io_png_gray_test PRIVATE ZLIB::ZLIB)
endif()
