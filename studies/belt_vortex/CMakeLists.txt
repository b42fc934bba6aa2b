# The belt-vortex study (the paper): an observer the CLI offers to scenarios that name it,
# with its figures (cairo). It uses libgranite's public API only.
add_library(granite_belt_vortex STATIC study.c persist.c report.c figures.c compare.c)
target_include_directories(granite_belt_vortex PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${CAIRO_INCLUDE})
target_link_libraries(granite_belt_vortex PUBLIC granite PRIVATE ${CAIRO_LIB} ${MATH_LIB})
