# The accuracy study (docs/accuracy.md), a benchmark, not a test: bench/accuracy/run.sh
# builds this target and runs it.
add_executable(bench_accuracy accuracy.c collide.c scene.c wplot.c)
target_include_directories(bench_accuracy PRIVATE ${CAIRO_INCLUDE})
target_compile_definitions(bench_accuracy PRIVATE GR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_accuracy PRIVATE granite ${CAIRO_LIB} ${MATH_LIB})
