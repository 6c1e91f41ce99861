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
foreach(suite scene_surface render design export tolerance)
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
