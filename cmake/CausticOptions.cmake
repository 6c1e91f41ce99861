# Helpers for the AUTO|ON|OFF dependency options and the shared compile flags.
include(CausticPythonCheck)

# Warnings for our own code only (never for third-party headers).
add_library(caustic_warnings INTERFACE)
target_compile_options(caustic_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>
  # GCC 12 reports false -Wrestrict (std::string, GCC bug 105651) and false
  # -Wfree-nonheap-object (inlined std::vector destructors) in optimised builds.
  $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU>>:-Wno-restrict -Wno-free-nonheap-object>)

# The code generation of every C++ file that includes the engine's headers: caustic_core links
# it PUBLIC, so a test or a tool is compiled for the same instruction set and with the same
# floating-point rules as the engine. Both matter: the sample loops' lanes (lanes.h) are
# 32-byte vectors passed by value between inline functions, whose calling convention differs
# between an AVX and a plain x86-64 file (an inline function's one kept copy, from either file,
# then reads the other's arguments wrongly); and a test that compares bits with the engine
# must round as it does.
# sqrt without errno lets the sample loop vectorise; no other fast-math liberties (NaN and
# Inf must behave). No FMA contraction: a sample's arithmetic is then the same IEEE operations
# whatever -march says, and the same as the CUDA kernels' (core/cuda, --fmad=false), so CPU
# and CUDA images agree to the rounding of the sums. OFF only to measure what that costs.
option(CAUSTIC_EXACT_ARITHMETIC "no FMA contraction on the CPU or in CUDA kernels (parity)" ON)
add_library(caustic_opt INTERFACE)
if(CAUSTIC_NATIVE)
  target_compile_options(caustic_opt INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-march=native>)
endif()
target_compile_options(caustic_opt INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>
  # GCC notes where a 32-byte vector argument's ABI changed in GCC 4.6 (the lanes, in a build
  # without -march=native), which concerns no interface of ours.
  $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU>>:-Wno-psabi>)
if(CAUSTIC_EXACT_ARITHMETIC)
  target_compile_options(caustic_opt INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
endif()
# A checking build: every report of a sanitizer ends the process (no recovery), so that a
# test fails on it. C++ only: nvcc takes no -fsanitize (configure such a build with
# CAUSTIC_WITH_CUDA=OFF; compute-sanitizer checks the kernels, bench/run_device.sh).
if(CAUSTIC_SANITIZE)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fsanitize=${CAUSTIC_SANITIZE}>
                      $<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize-recover=all>
                      $<$<COMPILE_LANGUAGE:CXX>:-fno-omit-frame-pointer>)
  add_link_options(-fsanitize=${CAUSTIC_SANITIZE})
endif()
# libFuzzer (tests/fuzz): coverage for every library, the fuzzer's main for its targets only.
if(CAUSTIC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CAUSTIC_FUZZ=ON needs clang (CXX=clang++; Debian: clang, "
                        "libclang-rt-14-dev), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fsanitize=fuzzer-no-link>)
endif()

function(_caustic_check_value var)
  if(NOT ${var} MATCHES "^(AUTO|ON|OFF)$")
    message(FATAL_ERROR "${var} must be AUTO, ON or OFF, not '${${var}}'")
  endif()
endfunction()

# caustic_optional(<option> <package> [find_package args...]) sets CAUSTIC_HAVE_<suffix>.
macro(caustic_optional option package)
  _caustic_check_value(${option})
  string(REPLACE "CAUSTIC_WITH_" "CAUSTIC_HAVE_" _have ${option})
  set(${_have} OFF)
  if(${option} STREQUAL "ON")
    find_package(${package} ${ARGN} REQUIRED)
    set(${_have} ON)
  elseif(${option} STREQUAL "AUTO")
    find_package(${package} ${ARGN} QUIET)
    if(${package}_FOUND)
      set(${_have} ON)
    endif()
  endif()
endmacro()

# OpenCASCADE (no version: its config wants an exact match) and OpenMesh come as a pair.
macro(caustic_optional_cad)
  _caustic_check_value(CAUSTIC_WITH_CAD)
  set(CAUSTIC_HAVE_CAD OFF)
  if(NOT CAUSTIC_WITH_CAD STREQUAL "OFF")
    if(CAUSTIC_WITH_CAD STREQUAL "ON")
      set(_req REQUIRED)
    else()
      set(_req QUIET)
    endif()
    find_package(OpenCASCADE ${_req})
    find_package(OpenMesh ${_req})
    if(OpenCASCADE_FOUND AND OpenMesh_FOUND)
      if(OpenCASCADE_VERSION VERSION_LESS 7.6)
        message(FATAL_ERROR "OpenCASCADE >= 7.6 is needed, found ${OpenCASCADE_VERSION}")
      endif()
      set(CAUSTIC_HAVE_CAD ON)
    endif()
  endif()
endmacro()

macro(caustic_optional_cuda)
  _caustic_check_value(CAUSTIC_WITH_CUDA)
  set(CAUSTIC_HAVE_CUDA OFF)
  if(NOT CAUSTIC_WITH_CUDA STREQUAL "OFF")
    include(CheckLanguage)
    check_language(CUDA)
    if(CMAKE_CUDA_COMPILER)
      if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
        set(CMAKE_CUDA_ARCHITECTURES ${CAUSTIC_CUDA_ARCHITECTURES})
      endif()
      enable_language(CUDA)
      find_package(CUDAToolkit REQUIRED)
      set(CMAKE_CUDA_STANDARD 20)
      set(CMAKE_CUDA_STANDARD_REQUIRED ON)
      set(CAUSTIC_HAVE_CUDA ON)
    elseif(CAUSTIC_WITH_CUDA STREQUAL "ON")
      message(FATAL_ERROR "CAUSTIC_WITH_CUDA=ON but no CUDA compiler was found")
    endif()
  endif()
endmacro()

macro(caustic_optional_python)
  _caustic_check_value(CAUSTIC_WITH_PYTHON)
  set(CAUSTIC_HAVE_PYTHON OFF)
  set(CAUSTIC_HAVE_PYTEST OFF)
  if(NOT CAUSTIC_WITH_PYTHON STREQUAL "OFF")
    if(CAUSTIC_WITH_PYTHON STREQUAL "ON")
      set(_req REQUIRED)
    else()
      set(_req QUIET)
    endif()
    find_package(Python3 COMPONENTS Interpreter Development.Module ${_req})
    find_package(pybind11 CONFIG ${_req})
    if(Python3_FOUND AND pybind11_FOUND)
      # The interpreter found first on PATH (pyenv, conda) may lack what the module needs at
      # import (NumPy) or what its tests run under (pytest): say so, and leave out what cannot
      # work, instead of building a module whose tests fail.
      caustic_python_modules(${Python3_EXECUTABLE} _missing numpy pytest)
      list(JOIN _missing " and " _missing_text)
      if(_missing AND CAUSTIC_WITH_PYTHON STREQUAL "ON")
        message(FATAL_ERROR "CAUSTIC_WITH_PYTHON=ON, but ${Python3_EXECUTABLE} cannot import "
                            "${_missing_text}: install them for it (Debian: python3-numpy "
                            "python3-pytest) or pass -DPython3_EXECUTABLE=/usr/bin/python3")
      endif()
      if("numpy" IN_LIST _missing)
        message(STATUS "caustic: Python module and its tests left out: ${Python3_EXECUTABLE} "
                       "cannot import ${_missing_text} (-DPython3_EXECUTABLE picks another)")
      else()
        set(CAUSTIC_HAVE_PYTHON ON)
        set(CAUSTIC_HAVE_PYTEST ON)
        if("pytest" IN_LIST _missing)
          set(CAUSTIC_HAVE_PYTEST OFF)
          message(STATUS "caustic: Python tests left out: ${Python3_EXECUTABLE} cannot import "
                         "pytest (-DPython3_EXECUTABLE picks another)")
        endif()
      endif()
    endif()
  endif()
endmacro()
