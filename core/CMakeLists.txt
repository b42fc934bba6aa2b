add_library(granite SHARED
  diag.c loader.c scenario.c params.c particles.c neighbor.c contacts.c walls.c setup.c
  generate.c sim.c output.c)
target_include_directories(granite PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${LTDL_INCLUDE} ${GSL_INCLUDE} ${CONFIG_INCLUDE})
target_link_libraries(granite PUBLIC ${CONFIG_LIB} PRIVATE ${LTDL_LIB} ${GSL_LIB} ${GSLCBLAS_LIB} ${MATH_LIB})
target_compile_definitions(granite PRIVATE
  GR_PLUGIN_BUILD_DIR="${GR_PLUGIN_BUILD_DIR}"
  GR_PLUGIN_INSTALL_DIR="${GR_PLUGIN_INSTALL_DIR}"
  GR_BUILD_ROOT="${CMAKE_BINARY_DIR}")
set_target_properties(granite PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0
  C_VISIBILITY_PRESET default)
install(TARGETS granite LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${PROJECT_SOURCE_DIR}/include/granite/plugin.h ${PROJECT_SOURCE_DIR}/include/granite/granite.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/granite)
