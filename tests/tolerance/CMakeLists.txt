# The tolerance study: error models, metrics, statistics, the study, the command and its page.
add_library(caustic_tolerance_fixture STATIC design_fixture.cpp)
target_include_directories(caustic_tolerance_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(caustic_tolerance_fixture PUBLIC caustic_tolerance caustic_imageio)

add_executable(caustic_tolerance_tests
  metrics_test.cpp
  study_test.cpp
  resume_test.cpp
)
target_link_libraries(caustic_tolerance_tests PRIVATE caustic_tolerance caustic_tolerance_fixture
  caustic_test_support GTest::gtest_main caustic_warnings)
# Many tiny renders: spinning OpenMP workers only steal the cores of parallel tests (ctest -j).
gtest_discover_tests(caustic_tolerance_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")

# The command and its page: runs `caustic`, Python (matplotlib) and headless Chromium.
add_executable(caustic_tolerance_cli_tests cli_report_test.cpp)
target_link_libraries(caustic_tolerance_cli_tests PRIVATE caustic_tolerance_fixture caustic_test_support GTest::gtest_main)
target_compile_definitions(caustic_tolerance_cli_tests PRIVATE CAUSTIC_BIN="$<TARGET_FILE:caustic>")
add_dependencies(caustic_tolerance_cli_tests caustic)
# One ctest entry: the suite renders its reports once and its tests share them.
if(CAUSTIC_HAVE_OPENIMAGEIO)
  add_test(NAME ToleranceCli.ReportsArePagesThatReproduce COMMAND caustic_tolerance_cli_tests)
  set_tests_properties(ToleranceCli.ReportsArePagesThatReproduce PROPERTIES
    ENVIRONMENT "OMP_WAIT_POLICY=passive" TIMEOUT 600)
endif()

# Interrupted and resumed studies: signals to the command, its checkpoint, --resume.
add_executable(caustic_tolerance_resume_tests cli_resume_test.cpp)
target_link_libraries(caustic_tolerance_resume_tests PRIVATE caustic_tolerance_fixture
  caustic_test_support GTest::gtest_main)
target_compile_definitions(caustic_tolerance_resume_tests PRIVATE CAUSTIC_BIN="$<TARGET_FILE:caustic>")
add_dependencies(caustic_tolerance_resume_tests caustic)
if(CAUSTIC_HAVE_OPENIMAGEIO)
  gtest_discover_tests(caustic_tolerance_resume_tests DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive" TIMEOUT 900)
endif()

# Studies shared by MPI processes (mpiexec): the same report for 1 and 2 processes as for
# none, and after a stop and --resume under mpiexec (a sample design: its target is an EXR).
if(CAUSTIC_HAVE_MPI AND CAUSTIC_HAVE_OPENIMAGEIO)
  add_test(NAME ToleranceMpi.ProcessCountAndResumeDoNotChangeTheReport
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_same_report.sh $<TARGET_FILE:caustic>
            ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR}/samples/eccv/design_c1
            ${CMAKE_CURRENT_BINARY_DIR}/mpi_same_report)
  set_tests_properties(ToleranceMpi.ProcessCountAndResumeDoNotChangeTheReport PROPERTIES
    TIMEOUT 600)
endif()

# The E-reflector sample (needs image files for its target).
if(CAUSTIC_HAVE_OPENIMAGEIO)
  add_executable(caustic_tolerance_sample_tests sample_test.cpp)
  target_link_libraries(caustic_tolerance_sample_tests PRIVATE caustic_tolerance caustic_test_support GTest::gtest_main)
  target_compile_definitions(caustic_tolerance_sample_tests PRIVATE
    CAUSTIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CAUSTIC_PYTHON="${CAUSTIC_PYTHON_EXECUTABLE}")
  gtest_discover_tests(caustic_tolerance_sample_tests DISCOVERY_TIMEOUT 60)
endif()
