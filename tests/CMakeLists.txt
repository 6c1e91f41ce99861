find_package(GTest REQUIRED)
include(GoogleTest)

# Shared helpers for building scenes in tests.
add_library(caustic_test_support STATIC support/test_scenes.cpp support/command.cpp)
target_include_directories(caustic_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(caustic_test_support PUBLIC caustic_core GTest::gtest)

# The inputs kept from fuzzing (tests/fuzz/corpus/<target>.tar.gz), unpacked once per
# configure: libFuzzer and the corpus test read folders.
set(CAUSTIC_FUZZ_CORPUS_DIR ${PROJECT_BINARY_DIR}/fuzz_corpus)
foreach(target scene surface image)
  set(archive ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${target}.tar.gz)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${archive})
  file(REMOVE_RECURSE ${CAUSTIC_FUZZ_CORPUS_DIR}/${target})
  file(ARCHIVE_EXTRACT INPUT ${archive} DESTINATION ${CAUSTIC_FUZZ_CORPUS_DIR})
endforeach()

# One folder per module; each adds its own test executables.
add_subdirectory(core)
add_subdirectory(cli)
if(CAUSTIC_FUZZ)
  add_subdirectory(fuzz)
endif()
foreach(module imageio cad_export tolerance cuda plugin docs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# The configure step's check of the Python interpreter (cmake/CausticPythonCheck.cmake).
if(CAUSTIC_HAVE_PYTHON)
  add_test(NAME Build.PythonCheckNamesWhatTheInterpreterLacks
    COMMAND ${CMAKE_COMMAND} -DPYTHON=${Python3_EXECUTABLE}
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/python_check
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/python_check_test.cmake)
endif()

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

# The engine's layers: each file includes only its own layer and those before it.
add_test(NAME Style.CoreLayers
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/style/core_layers.py ${PROJECT_SOURCE_DIR}/core)

# The stored samples name no folder of the machine they were made on (a design folder
# records its scene relative to itself): grep finds nothing (exit 1), not an error (2).
add_test(NAME Samples.HoldNoMachinePaths
  COMMAND bash -c "grep -rnE '/work|/root|/home|/tmp' '${PROJECT_SOURCE_DIR}/samples'; test $? -eq 1")
