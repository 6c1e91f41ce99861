# caustic_python_modules(<python> <missing_var> <module>...): sets <missing_var> to the modules
# (of those listed) that the interpreter <python> cannot import, "" when it has them all.
# Each one is tried on its own, so that the message can name exactly what is missing.
function(caustic_python_modules python missing_var)
  set(missing "")
  foreach(m ${ARGN})
    execute_process(COMMAND ${python} -c "import ${m}" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET
                    TIMEOUT 60)
    if(NOT rc EQUAL 0)
      list(APPEND missing ${m})
    endif()
  endforeach()
  set(${missing_var} "${missing}" PARENT_SCOPE)
endfunction()
