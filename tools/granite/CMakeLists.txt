# The default scene is compiled into the binary, so `granite run` works from anywhere.
set(GR_DEFAULT_CFG ${PROJECT_SOURCE_DIR}/studies/belt_vortex/scenarios/belt_vortex.cfg)
set(GR_DEFAULT_C ${CMAKE_CURRENT_BINARY_DIR}/default_scenario.c)
add_custom_command(OUTPUT ${GR_DEFAULT_C}
  COMMAND ${CMAKE_COMMAND} -DIN=${GR_DEFAULT_CFG} -DOUT=${GR_DEFAULT_C} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${GR_DEFAULT_CFG} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake)
add_executable(granite_cli main.c commands.c ab.c ab_catalog.c ab_jobs.c ab_plot.c ab_run.c
  ab_table.c outdir.c plugin_check.c ${GR_DEFAULT_C})
target_include_directories(granite_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PLPLOT_INCLUDE_DIRS})
set_target_properties(granite_cli PROPERTIES OUTPUT_NAME granite
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
  INSTALL_RPATH "$ORIGIN/${GR_LIB_REL_BINDIR}")   # relocatable: finds the lib it was installed with
target_link_libraries(granite_cli PRIVATE granite granite_belt_vortex granite_conformance ${PLPLOT_LINK_LIBRARIES}
  ${MATH_LIB})
install(TARGETS granite_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
