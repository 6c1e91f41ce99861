# The examples of README.md and docs/*.md, run as a reader types them (run_examples.py; the
# markers are in docs/robustness.md, "Documented examples"): one test per file, Docs.<file>,
# and the runner's own tests. They need the whole build the docs describe: the command, the
# Python module (and pytest), the benchmarks; FreeCAD for docs/freecad.md.
if(NOT TARGET _caustic OR NOT CAUSTIC_HAVE_PYTEST)
  return()
endif()

set(CAUSTIC_DOCS_RUNNER ${CMAKE_CURRENT_SOURCE_DIR}/run_examples.py)
file(GLOB CAUSTIC_DOC_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
foreach(doc ${PROJECT_SOURCE_DIR}/README.md ${CAUSTIC_DOC_FILES})
  get_filename_component(stem ${doc} NAME_WE)
  if(stem STREQUAL "benchmarks" AND NOT CAUSTIC_BUILD_BENCHMARKS)
    message(STATUS "caustic: Docs.benchmarks left out: CAUSTIC_BUILD_BENCHMARKS is OFF")
    continue()
  endif()
  add_test(NAME Docs.${stem}
    COMMAND ${Python3_EXECUTABLE} ${CAUSTIC_DOCS_RUNNER} ${doc}
            --source ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR})
  # Examples that design or benchmark take minutes on two cores (each block has its own
  # limit in the runner as well).
  set_tests_properties(Docs.${stem} PROPERTIES TIMEOUT 1500 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endforeach()

add_test(NAME Docs.Runner
  COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR}/test_run_examples.py)
set_tests_properties(Docs.Runner PROPERTIES ENVIRONMENT
  "CAUSTIC_SOURCE_DIR=${PROJECT_SOURCE_DIR};CAUSTIC_BUILD_DIR=${PROJECT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
