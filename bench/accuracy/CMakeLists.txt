# The accuracy study (docs/accuracy.md), a benchmark, not a test: bench/accuracy/run.sh
# builds this target and runs it.
add_executable(bench_accuracy accuracy.c collide.c scene.c wplot.c)
target_include_directories(bench_accuracy PRIVATE ${PLPLOT_INCLUDE_DIRS})
target_compile_definitions(bench_accuracy PRIVATE GR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_accuracy PRIVATE granite ${PLPLOT_LINK_LIBRARIES} ${MATH_LIB})
