# Targets read through OpenImageIO: extreme images (all zero, one bright pixel, NaN, Inf), and
# the encoding of each format (files written here by OpenImageIO, as another program would).
if(CAUSTIC_HAVE_OPENIMAGEIO)
  add_executable(caustic_imageio_tests target_io_test.cpp image_header_test.cpp
    target_encoding_test.cpp)
  target_link_libraries(caustic_imageio_tests PRIVATE caustic_imageio caustic_test_support
    OpenImageIO::OpenImageIO GTest::gtest_main caustic_warnings)
  target_compile_definitions(caustic_imageio_tests PRIVATE CAUSTIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(caustic_imageio_tests DISCOVERY_TIMEOUT 60)
endif()

# NumPy .npy targets, in every build (the only targets a build without OpenImageIO reads):
# NumPy's own files, orientation, bad files, a design from an .npy target.
add_executable(caustic_npy_tests npy_test.cpp)
target_link_libraries(caustic_npy_tests PRIVATE caustic_imageio caustic_test_support
  GTest::gtest_main caustic_warnings)
gtest_discover_tests(caustic_npy_tests DISCOVERY_TIMEOUT 60)
