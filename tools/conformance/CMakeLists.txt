# The plugin conformance harness: `granite plugin-check`, and a library third-party plugin
# CI links (granite::conformance) to run the same checks on its own builds.
add_library(granite_conformance STATIC conformance.c)
set_target_properties(granite_conformance PROPERTIES POSITION_INDEPENDENT_CODE ON
  EXPORT_NAME conformance)
target_include_directories(granite_conformance PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/granite>)
target_link_libraries(granite_conformance PUBLIC granite PRIVATE ${MATH_LIB})
add_library(granite::conformance ALIAS granite_conformance)
install(TARGETS granite_conformance EXPORT graniteTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES granite_conformance.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/granite)
