find_package(GTest REQUIRED)
include(GoogleTest)

# Shared helpers for building scenes in tests.
add_library(caustic_test_support STATIC support/test_scenes.cpp)
target_include_directories(caustic_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(caustic_test_support PUBLIC caustic_core GTest::gtest)

add_executable(caustic_core_tests
  core/bspline_test.cpp
  core/sampling_test.cpp
  core/optics_test.cpp
  core/flux_test.cpp
  core/mirror_lens_test.cpp
  core/renderer_test.cpp
  core/scene_io_test.cpp
)
target_link_libraries(caustic_core_tests PRIVATE caustic_core caustic_test_support GTest::gtest_main caustic_warnings)
gtest_discover_tests(caustic_core_tests DISCOVERY_TIMEOUT 60)

# The command line, driven as a user would: exit codes, messages, files written or not.
add_executable(caustic_cli_tests cli/cli_test.cpp)
target_link_libraries(caustic_cli_tests PRIVATE caustic_core caustic_imageio GTest::gtest_main)
target_compile_definitions(caustic_cli_tests PRIVATE
  CAUSTIC_BIN="$<TARGET_FILE:caustic>"
  CAUSTIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CAUSTIC_HAVE_OIIO=$<BOOL:${CAUSTIC_HAVE_OPENIMAGEIO}>)
add_dependencies(caustic_cli_tests caustic)
gtest_discover_tests(caustic_cli_tests DISCOVERY_TIMEOUT 60)

# Style: our sources follow .clang-format (CI fails otherwise).
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  file(GLOB_RECURSE CAUSTIC_STYLE_SOURCES CONFIGURE_DEPENDS
    ${PROJECT_SOURCE_DIR}/core/*.h ${PROJECT_SOURCE_DIR}/core/*.cpp ${PROJECT_SOURCE_DIR}/core/*.cu
    ${PROJECT_SOURCE_DIR}/core/*.cuh ${PROJECT_SOURCE_DIR}/imageio/*.h ${PROJECT_SOURCE_DIR}/imageio/*.cpp
    ${PROJECT_SOURCE_DIR}/cad_export/*.h ${PROJECT_SOURCE_DIR}/cad_export/*.cpp
    ${PROJECT_SOURCE_DIR}/tolerance/*.h ${PROJECT_SOURCE_DIR}/tolerance/*.cpp
    ${PROJECT_SOURCE_DIR}/plugin/*.h ${PROJECT_SOURCE_DIR}/plugin/*.cpp
    ${PROJECT_SOURCE_DIR}/tests/*.h ${PROJECT_SOURCE_DIR}/tests/*.cpp
    ${PROJECT_SOURCE_DIR}/bench/*.h ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  add_test(NAME Style.ClangFormat COMMAND ${CLANG_FORMAT} --dry-run -Werror ${CAUSTIC_STYLE_SOURCES})
endif()
