# The Python package `caustic` (Python 3 of the configure step: Debian's /usr/bin/python3,
# the one FreeCAD 0.20 embeds): the compiled _caustic and the thin package around it, laid
# out in ${PROJECT_BINARY_DIR}/python/caustic so that PYTHONPATH=build/python imports it.
set(CAUSTIC_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
pybind11_add_module(_caustic
  src/module.cpp
  src/py_design.cpp
  src/py_export.cpp
  src/py_tolerance.cpp
)
target_link_libraries(_caustic PRIVATE caustic_core caustic_backends caustic_imageio
  caustic_frontend caustic_warnings)
if(TARGET caustic_cad)
  target_link_libraries(_caustic PRIVATE caustic_cad)
  target_compile_definitions(_caustic PRIVATE CAUSTIC_HAVE_CAD=1)
else()
  target_compile_definitions(_caustic PRIVATE CAUSTIC_HAVE_CAD=0)
endif()
if(TARGET caustic_tolerance)
  target_link_libraries(_caustic PRIVATE caustic_tolerance)
  target_compile_definitions(_caustic PRIVATE CAUSTIC_HAVE_TOLERANCE=1)
else()
  target_compile_definitions(_caustic PRIVATE CAUSTIC_HAVE_TOLERANCE=0)
endif()
set_target_properties(_caustic PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CAUSTIC_PYTHON_DIR}/caustic)

# The pure-Python part, copied beside the extension (re-copied when it changes).
file(GLOB CAUSTIC_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/caustic/*.py)
foreach(f ${CAUSTIC_PY_SOURCES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${CAUSTIC_PYTHON_DIR}/caustic/${name} COPYONLY)
endforeach()
