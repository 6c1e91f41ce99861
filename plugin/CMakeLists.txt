# The front ends: the `caustic` command, the Python module and the FreeCAD workbench. They
# only wire the libraries together.
add_subdirectory(common)
add_subdirectory(cli)
if(CAUSTIC_HAVE_PYTHON)
  add_subdirectory(python)
endif()
