# The backend factory and the fixed-point flux bound run everywhere; the CUDA renderer's tests
# are built whenever the CUDA backend is, and skip (GTEST_SKIP) when no device is present.
add_executable(caustic_backend_tests backend_test.cpp flux_quantum_test.cpp)
target_link_libraries(caustic_backend_tests PRIVATE caustic_backends caustic_test_support
  GTest::gtest_main caustic_warnings)
target_compile_definitions(caustic_backend_tests PRIVATE
  CAUSTIC_TEST_HAVE_CUDA=$<BOOL:${CAUSTIC_HAVE_CUDA}>)
gtest_discover_tests(caustic_backend_tests DISCOVERY_TIMEOUT 60)

if(TARGET caustic_cuda)
  add_executable(caustic_cuda_tests cuda_renderer_test.cpp cuda_spsa_test.cpp cuda_extremes_test.cpp
    cuda_derivative_test.cpp)
  target_link_libraries(caustic_cuda_tests PRIVATE caustic_cuda CUDA::cudart_static caustic_test_support
    GTest::gtest_main caustic_warnings)
  gtest_discover_tests(caustic_cuda_tests DISCOVERY_TIMEOUT 60)
endif()
