# The front ends beyond the command line: the Python module (pytest, one ctest per file) and
# the FreeCAD workbench (freecadcmd headless, and the GUI under Xvfb).
if(NOT TARGET _caustic)
  return()
endif()

set(CAUSTIC_PYTEST_ENV
  "PYTHONPATH=${CAUSTIC_PYTHON_DIR}"
  "CAUSTIC_BIN=$<TARGET_FILE:caustic>"
  "CAUSTIC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "PYTHONDONTWRITEBYTECODE=1")
# Only with an interpreter that has pytest (cmake/CausticOptions.cmake checks it).
if(NOT CAUSTIC_HAVE_PYTEST)
  set(CAUSTIC_PYTEST_SUITES "")
else()
  set(CAUSTIC_PYTEST_SUITES scene_surface render design export tolerance images)
endif()
foreach(suite ${CAUSTIC_PYTEST_SUITES})
  string(REPLACE "_" ";" words ${suite})
  set(name "")
  foreach(w ${words})
    string(SUBSTRING ${w} 0 1 first)
    string(TOUPPER ${first} first)
    string(SUBSTRING ${w} 1 -1 rest)
    string(APPEND name ${first}${rest})
  endforeach()
  add_test(NAME Python.${name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${suite}.py)
  set_tests_properties(Python.${name} PROPERTIES ENVIRONMENT "${CAUSTIC_PYTEST_ENV}")
endforeach()

# The FreeCAD workbench, installed by scripts/install-freecad.sh into a HOME of its own (the
# user Mod directory FreeCAD 0.20 scans), then run headless by freecadcmd and in the GUI
# under Xvfb. freecad and xvfb come from scripts/install-deps.sh: a missing one fails.
find_program(CAUSTIC_FREECADCMD_PLUGIN freecadcmd)
find_program(CAUSTIC_FREECAD_GUI freecad)
find_program(CAUSTIC_XVFB_RUN xvfb-run)
set(CAUSTIC_FREECAD_HOME ${CMAKE_CURRENT_BINARY_DIR}/freecad_home)
set(CAUSTIC_FREECAD_ENV
  "HOME=${CAUSTIC_FREECAD_HOME}"
  "CAUSTIC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "CAUSTIC_FREECAD_TEST_DIR=${CMAKE_CURRENT_SOURCE_DIR}/freecad"
  "PYTHONDONTWRITEBYTECODE=1"
  # FreeCAD's start page is a Chromium view, which refuses to run as root without this.
  "QTWEBENGINE_DISABLE_SANDBOX=1")
if(NOT CAUSTIC_FREECADCMD_PLUGIN)
  add_test(NAME FreeCad.Workbench COMMAND ${CMAKE_COMMAND} -E echo
    "freecadcmd not found: install freecad (scripts/install-deps.sh)")
  set_tests_properties(FreeCad.Workbench PROPERTIES WILL_FAIL TRUE)
  return()
endif()
set(CAUSTIC_FREECAD_RUNNER ${CMAKE_CURRENT_SOURCE_DIR}/freecad/run_tests.py)

add_test(NAME FreeCad.InstallCommand
  COMMAND ${CMAKE_COMMAND} -E env "HOME=${CAUSTIC_FREECAD_HOME}"
          ${PROJECT_SOURCE_DIR}/scripts/install-freecad.sh --build-dir ${PROJECT_BINARY_DIR})
set_tests_properties(FreeCad.InstallCommand PROPERTIES FIXTURES_SETUP freecad_workbench)

add_test(NAME FreeCad.Workbench
  COMMAND ${CAUSTIC_FREECADCMD_PLUGIN} -c "exec(open('${CAUSTIC_FREECAD_RUNNER}').read())")
set_tests_properties(FreeCad.Workbench PROPERTIES FIXTURES_REQUIRED freecad_workbench
  ENVIRONMENT "${CAUSTIC_FREECAD_ENV};CAUSTIC_FREECAD_TESTS=test_workbench")

# The runner's exit code carries a failing check (freecadcmd alone would exit 0).
add_test(NAME FreeCad.FailingCheckFailsTheRun
  COMMAND ${CAUSTIC_FREECADCMD_PLUGIN} -c "exec(open('${CAUSTIC_FREECAD_RUNNER}').read())")
set_tests_properties(FreeCad.FailingCheckFailsTheRun PROPERTIES WILL_FAIL TRUE
  FIXTURES_REQUIRED freecad_workbench
  ENVIRONMENT "${CAUSTIC_FREECAD_ENV};CAUSTIC_FREECAD_TESTS=test_always_fails")

if(CAUSTIC_FREECAD_GUI AND CAUSTIC_XVFB_RUN)
  add_test(NAME FreeCad.GuiSession
    COMMAND ${CAUSTIC_XVFB_RUN} -a -s "-screen 0 1280x900x24" ${CAUSTIC_FREECAD_GUI}
            ${CMAKE_CURRENT_SOURCE_DIR}/freecad/gui_session.py)
  set_tests_properties(FreeCad.GuiSession PROPERTIES FIXTURES_REQUIRED freecad_workbench
    TIMEOUT 600
    # Unsaved documents keep their runs in the temporary folder: here, the test's HOME.
    ENVIRONMENT "${CAUSTIC_FREECAD_ENV};TMPDIR=${CAUSTIC_FREECAD_HOME};CAUSTIC_GUI_TARGET=${PROJECT_SOURCE_DIR}/samples/freecad/ring.png;CAUSTIC_GUI_TIMEOUT_MS=300000")
else()
  add_test(NAME FreeCad.GuiSession COMMAND ${CMAKE_COMMAND} -E echo
    "freecad or xvfb-run not found: install freecad and xvfb (scripts/install-deps.sh)")
  set_tests_properties(FreeCad.GuiSession PROPERTIES WILL_FAIL TRUE)
endif()
