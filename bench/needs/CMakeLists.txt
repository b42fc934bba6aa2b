# Benchmark, not a test: the cost of laws a scene loads but does not use (docs/performance.md,
# "Only the physics a scene calls for"). Run: build/bench/needs/bench_needs [--help]
add_executable(bench_needs needs.c)
target_link_libraries(bench_needs PRIVATE granite ${MATH_LIB})
