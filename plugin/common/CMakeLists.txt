# What the front ends share beyond the libraries: the design folder every design run writes,
# and the checkpoint it keeps while it runs.
add_library(caustic_frontend STATIC src/design_output.cpp src/design_checkpoint.cpp)
target_include_directories(caustic_frontend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(caustic_frontend PUBLIC caustic_core caustic_imageio PRIVATE caustic_warnings)
