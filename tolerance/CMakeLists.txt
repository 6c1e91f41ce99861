# caustic_tolerance: the milling-tolerance Monte Carlo and its report. Depends on the engine
# and on image files; the page's plots come from tolerance/report/make_report.py (matplotlib).
add_library(caustic_tolerance
  src/ssim.cpp
  src/image_metrics.cpp
  src/tolerance_stats.cpp
  src/tolerance_spec.cpp
  src/design_folder.cpp
  src/tolerance_study.cpp
  src/tolerance_report.cpp
  src/tolerance_checkpoint.cpp
)
add_library(caustic::tolerance ALIAS caustic_tolerance)
target_include_directories(caustic_tolerance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(caustic_tolerance
  PUBLIC caustic_core caustic_imageio
  PRIVATE caustic_warnings caustic_opt)
