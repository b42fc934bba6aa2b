add_library(granite SHARED
  diag.c loader.c scenario.c params.c particles.c neighbor.c contacts.c walls.c setup.c
  generate.c sim.c output.c checkpoint.c cache.c figures.c report.c threads.c guards.c)
target_include_directories(granite PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${LTDL_INCLUDE} ${GSL_INCLUDE} ${CONFIG_INCLUDE} ${CAIRO_INCLUDE})
find_package(Threads REQUIRED)
target_link_libraries(granite PUBLIC ${CONFIG_LIB} PRIVATE Threads::Threads ${LTDL_LIB} ${CAIRO_LIB} ${GSL_LIB} ${GSLCBLAS_LIB} ${MATH_LIB})
target_compile_definitions(granite PRIVATE
  GR_PLUGIN_BUILD_DIR="${GR_PLUGIN_BUILD_DIR}"
  GR_PLUGIN_INSTALL_DIR="${GR_PLUGIN_INSTALL_DIR}"
  GR_BUILD_ROOT="${CMAKE_BINARY_DIR}"
  GR_PLUGIN_REL_LIBDIR="${GR_PLUGIN_REL_LIBDIR}"
  GR_PLUGIN_REL_BINDIR="${GR_PLUGIN_REL_BINDIR}")
set_target_properties(granite PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0
  C_VISIBILITY_PRESET default)
# What a plugin compiles against: the headers and nothing to link (granite::plugin).
add_library(granite_plugin INTERFACE)
target_include_directories(granite_plugin INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(granite_plugin PROPERTIES EXPORT_NAME plugin)
add_library(granite::plugin ALIAS granite_plugin)
add_library(granite::granite ALIAS granite)
install(TARGETS granite granite_plugin EXPORT graniteTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_SOURCE_DIR}/include/granite/plugin.h ${PROJECT_SOURCE_DIR}/include/granite/granite.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/granite)
