# libgranite: the engine, the plugin host, the scene, the file formats and the generic
# observables, one folder each (docs/architecture.md). Compiled once as objects, linked as
# the shared library people use (only the gr_ functions of include/granite/ exported) and as
# a static library with every symbol, for the white-box fuzz harnesses.
set(GR_LIB_SOURCES
  engine/chain.c engine/diag.c engine/guards.c engine/initial.c engine/neighbor.c engine/pairs.c
  engine/contacts.c engine/particles.c engine/sim.c engine/state.c engine/step.c engine/threads.c engine/walls.c
  host/chain.c host/instance.c host/params.c host/registry.c
  io/cache.c io/checkpoint.c io/files.c io/paraview.c io/vtk.c io/walls_csv.c
  observe/flow.c observe/heap.c observe/paired.c observe/series.c observe/window.c
  scene/build.c scene/cache.c scene/generate.c scene/identity.c scene/keys.c scene/lookup.c
  scene/run.c scene/scenario.c scene/stages.c scene/text.c)
add_library(granite_objects OBJECT ${GR_LIB_SOURCES})
set_target_properties(granite_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
  C_VISIBILITY_PRESET hidden)
target_include_directories(granite_objects PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${LTDL_INCLUDE} ${GSL_INCLUDE} ${CONFIG_INCLUDE}
  ${ZLIB_INCLUDE})
set_source_files_properties(host/registry.c PROPERTIES COMPILE_DEFINITIONS
  "GR_PLUGIN_BUILD_DIR=\"${GR_PLUGIN_BUILD_DIR}\";GR_PLUGIN_INSTALL_DIR=\"${GR_PLUGIN_INSTALL_DIR}\";GR_BUILD_ROOT=\"${CMAKE_BINARY_DIR}\";GR_PLUGIN_REL_LIBDIR=\"${GR_PLUGIN_REL_LIBDIR}\";GR_PLUGIN_REL_BINDIR=\"${GR_PLUGIN_REL_BINDIR}\"")
find_package(Threads REQUIRED)
set(GR_LIB_DEPS Threads::Threads ${CONFIG_LIB} ${LTDL_LIB} ${GSL_LIB} ${GSLCBLAS_LIB} ${ZLIB_LIB} ${MATH_LIB}
  ${CMAKE_DL_LIBS})

add_library(granite SHARED $<TARGET_OBJECTS:granite_objects>)
target_include_directories(granite PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(granite PRIVATE ${GR_LIB_DEPS})
set_target_properties(granite PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)

# every symbol, for tests/fuzz (white box); not installed
add_library(granite_internal STATIC $<TARGET_OBJECTS:granite_objects>)
target_include_directories(granite_internal PUBLIC ${PROJECT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_SOURCE_DIR} ${CONFIG_INCLUDE})
target_link_libraries(granite_internal PUBLIC ${GR_LIB_DEPS})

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
file(GLOB GR_PUBLIC_HEADERS ${PROJECT_SOURCE_DIR}/include/granite/*.h)
install(FILES ${GR_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/granite)
