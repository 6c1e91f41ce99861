# libFuzzer targets (CAUSTIC_FUZZ=ON, clang): the scene, surface and image parsers. Each
# replays, as a test, the inputs kept from earlier runs (corpus/<target>.tar.gz, unpacked in
# CAUSTIC_FUZZ_CORPUS_DIR) and the bad-input corpus of its kind; scripts/test-checks.sh
# fuzzes each for a minute from them.
foreach(target scene surface image)
  add_executable(caustic_fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(caustic_fuzz_${target} PRIVATE caustic_core caustic_imageio
    caustic_tolerance caustic_warnings)
  target_link_options(caustic_fuzz_${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(caustic_fuzz_${target} PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  string(SUBSTRING ${target} 0 1 first)
  string(TOUPPER ${first} first)
  string(SUBSTRING ${target} 1 -1 rest)
  # -runs=0: every input of the folders once, nothing new.
  add_test(NAME Fuzz.${first}${rest}KeptInputsRunClean
    COMMAND caustic_fuzz_${target} -runs=0 -rss_limit_mb=4096
            ${CAUSTIC_FUZZ_CORPUS_DIR}/${target} ${PROJECT_SOURCE_DIR}/tests/corpus/${target})
endforeach()
