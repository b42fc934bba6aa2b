# The belt-vortex study (the paper): an observer the CLI offers to scenarios that name it,
# with its figures (PLplot). It uses libgranite's public API only.
add_library(granite_belt_vortex STATIC study.c persist.c report.c figures.c compare.c)
target_include_directories(granite_belt_vortex PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${PLPLOT_INCLUDE_DIRS})
target_link_libraries(granite_belt_vortex PUBLIC granite PRIVATE ${PLPLOT_LINK_LIBRARIES} ${MATH_LIB})
# the same study as a module a program loads at run time (the Python package offers it to
# scenarios as the CLI does), finding gr_belt_vortex_study in it by name
add_library(granite_study_belt_vortex MODULE study.c persist.c report.c figures.c compare.c)
target_include_directories(granite_study_belt_vortex PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  ${PLPLOT_INCLUDE_DIRS})
target_link_libraries(granite_study_belt_vortex PRIVATE granite ${PLPLOT_LINK_LIBRARIES} ${MATH_LIB})
set_target_properties(granite_study_belt_vortex PROPERTIES PREFIX "" OUTPUT_NAME
  "belt_vortex" INSTALL_RPATH "$ORIGIN/../..")
install(TARGETS granite_study_belt_vortex LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/granite/studies)
