# reports: HTML reports and colour-mapped figures (metrics results in, HTML out).
dnd_folder_sources(sources)
if(NOT TARGET dnd_metrics)
  # The evaluation report and its parts read metrics results.
  list(FILTER sources EXCLUDE REGEX "(eval_report|report_tables|report_plots|frame_views|frame_pages|qualitative_grid|point_cloud_view)\\.cc$")
endif()
# The 3D views: point clouds as .vtp and offscreen renders (Debian's VTK 9.1 renders through
# GLX only, so reports/render_display.h opens $DISPLAY or starts Xvfb; Xlib for that).
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML RenderingCore
             RenderingOpenGL2)
find_package(X11 REQUIRED)
dnd_library(dnd_reports ${sources})
target_link_libraries(dnd_reports PUBLIC dnd_core_io
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::RenderingCore
          VTK::RenderingOpenGL2 X11::X11)
# Registers RenderingOpenGL2's factories (vtkRenderWindow::New() -> vtkXOpenGLRenderWindow).
vtk_module_autoinit(TARGETS dnd_reports MODULES VTK::RenderingCore VTK::RenderingOpenGL2)
if(TARGET dnd_metrics)
  target_link_libraries(dnd_reports PUBLIC dnd_metrics PRIVATE opencv_imgproc opencv_imgcodecs)
  dnd_folder_tests(dnd_reports dnd_metrics_testing)
endif()
# The report in a real browser (reports/browser_check.py; skipped without chromium-headless-shell).
# It generates its report with `dnd bench report`, so it needs the benchmark folder.
if(DND_BUILD_TESTS AND TARGET dnd_metrics AND "benchmark" IN_LIST DND_FOLDERS)
  add_test(NAME reports_browser_check
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser_check.py --dnd $<TARGET_FILE:dnd>
            --work ${CMAKE_BINARY_DIR}/test_tmp/reports_browser_check)
  set_tests_properties(reports_browser_check PROPERTIES LABELS "browser;slow" SKIP_RETURN_CODE 77
    TIMEOUT 300)
endif()
