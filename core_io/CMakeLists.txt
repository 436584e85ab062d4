# core_io: image and depth I/O (OpenImageIO, libtiff, OpenCV), split validation.
dnd_folder_sources(sources)
dnd_library(dnd_core_io ${sources})
target_link_libraries(dnd_core_io PUBLIC dnd_core opencv_core PRIVATE opencv_imgcodecs opencv_imgproc OpenImageIO::OpenImageIO TIFF::TIFF)
target_include_directories(dnd_core_io SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
dnd_folder_tests(dnd_core_io)
dnd_folder_benchmarks(dnd_core_io)
