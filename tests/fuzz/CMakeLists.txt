# libFuzzer harnesses (GRANITE_FUZZ=ON, clang): the scenario parser and simulation setup,
# the CSV particle reader, the checkpoint reader, a stages list's wall overrides and the
# initial-state check. .ci/fuzz builds and runs them; their
# crash inputs, once fixed, go to tests/fuzz/regressions/ and are replayed by the ordinary
# test tests/test_fuzz_regressions.c.
foreach(name scenario csv checkpoint stages initial)
  add_executable(fuzz_${name} fuzz_${name}.c)
  target_link_libraries(fuzz_${name} PRIVATE granite_internal ${MATH_LIB})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
