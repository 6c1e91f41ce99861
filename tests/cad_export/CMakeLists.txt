# CAD export: the exact conversion read back by OpenCASCADE, volumes, watertight meshes
# checked by OpenMesh and admesh, a real CAD client (FreeCAD) importing our STEP, and the
# command's errors. Without CAD support (CAUSTIC_HAVE_CAD off) there is nothing to test.
if(NOT TARGET caustic_cad)
  return()
endif()
# admesh and freecadcmd come from scripts/install-deps.sh: a missing one fails its test.
find_program(CAUSTIC_ADMESH admesh)
find_program(CAUSTIC_FREECADCMD freecadcmd)
if(NOT CAUSTIC_ADMESH)
  set(CAUSTIC_ADMESH "")
endif()
if(NOT CAUSTIC_FREECADCMD)
  set(CAUSTIC_FREECADCMD "")
endif()

add_executable(caustic_cad_tests
  cad_fixtures.cpp
  analysis_test.cpp
  mesh_test.cpp
  faceted_test.cpp
  brep_test.cpp
  freecad_test.cpp
  cli_export_test.cpp
)
target_link_libraries(caustic_cad_tests PRIVATE caustic_cad caustic_core GTest::gtest_main
  caustic_warnings TKernel TKMath TKG3d TKBRep TKGeomBase TKTopAlgo TKShHealing TKXSBase TKSTEP
  TKSTEPBase TKIGES)
target_compile_definitions(caustic_cad_tests PRIVATE
  CAUSTIC_BIN="$<TARGET_FILE:caustic>"
  CAUSTIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CAUSTIC_ADMESH="${CAUSTIC_ADMESH}"
  CAUSTIC_FREECADCMD="${CAUSTIC_FREECADCMD}")
add_dependencies(caustic_cad_tests caustic)
gtest_discover_tests(caustic_cad_tests DISCOVERY_TIMEOUT 60)
