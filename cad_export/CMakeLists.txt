# caustic_cad: STEP/IGES through OpenCASCADE, meshes through OpenMesh, and the
# manufacturability report. OCCT and OpenMesh live in separate translation units (OCCT's
# Handle macro breaks OpenMesh's headers): occt_part.cpp, occt_faceted.cpp and brep_export.cpp
# include OCCT, mesh_export.cpp includes OpenMesh, everything else includes neither.
add_library(caustic_cad
  src/export_options.cpp
  src/tessellation.cpp
  src/surface_analysis.cpp
  src/piecewise_analysis.cpp
  src/part.cpp
  src/part_mesh.cpp
  src/faceted_part.cpp
  src/manufacturability.cpp
  src/cad_export.cpp
  src/mesh_export.cpp
  src/occt_part.cpp
  src/brep_export.cpp
  src/occt_faceted.cpp
)
add_library(caustic::cad ALIAS caustic_cad)
target_include_directories(caustic_cad PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# OCCT's headers are public only through occt_part.h, for OCCT translation units.
target_include_directories(caustic_cad SYSTEM PUBLIC ${OpenCASCADE_INCLUDE_DIR})
target_link_libraries(caustic_cad
  PUBLIC caustic_core TKernel TKMath TKG3d TKBRep
  PRIVATE OpenMeshCore TKGeomBase TKGeomAlgo TKTopAlgo TKPrim TKBO TKShHealing TKOffset
          TKXSBase TKSTEP TKSTEPBase TKIGES caustic_warnings caustic_opt)
