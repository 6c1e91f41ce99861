# caustic_imageio: image files at the edge of the engine, through OpenImageIO when present.
if(CAUSTIC_HAVE_OPENIMAGEIO)
  add_library(caustic_imageio src/image_io_oiio.cpp src/exr_header.cpp src/npy_image.cpp
    src/target_io.cpp)
  target_link_libraries(caustic_imageio PRIVATE OpenImageIO::OpenImageIO)
else()
  add_library(caustic_imageio src/image_io_none.cpp src/npy_image.cpp src/target_io.cpp)
endif()
target_include_directories(caustic_imageio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(caustic_imageio PUBLIC caustic_core PRIVATE caustic_warnings)
