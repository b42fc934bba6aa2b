# The plugin SDK as installed: headers (include/granite/), libgranite and the CMake export set, a CMake
# package (find_package(granite): granite::granite, granite::plugin, granite_add_plugin(),
# GRANITE_PLUGIN_DIR) and a pkg-config file (granite.pc). Both are relocatable: paths are
# relative to where the files land, so `cmake --install build --prefix P` works for any P.
include(CMakePackageConfigHelpers)

set(GR_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/granite)
set(GR_INCLUDE_INSTALL_DIR ${CMAKE_INSTALL_INCLUDEDIR})

# the plugin ABI version, read from the header so the two cannot disagree
file(READ ${PROJECT_SOURCE_DIR}/include/granite/plugin.h GR_PLUGIN_H)
string(REGEX MATCH "#define GR_ABI_MAJOR ([0-9]+)" _ "${GR_PLUGIN_H}")
set(GR_ABI_MAJOR ${CMAKE_MATCH_1})
string(REGEX MATCH "#define GR_ABI_MINOR ([0-9]+)" _ "${GR_PLUGIN_H}")
set(GR_ABI_MINOR ${CMAKE_MATCH_1})
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/include/granite/plugin.h)

# Packages whose imported targets libgranite's link interface names (OpenMP::OpenMP_C)
# must be found again by whoever finds granite, before its targets are imported.
set(GR_CONFIG_DEPENDENCIES "")
get_target_property(_gr_iface granite INTERFACE_LINK_LIBRARIES)
set(_gr_pkgs "")
foreach(_gr_lib IN LISTS _gr_iface)
  if(_gr_lib MATCHES "^([A-Za-z0-9_]+)::" AND NOT CMAKE_MATCH_1 STREQUAL "granite")
    list(APPEND _gr_pkgs ${CMAKE_MATCH_1})
  endif()
endforeach()
list(REMOVE_DUPLICATES _gr_pkgs)
foreach(_gr_pkg IN LISTS _gr_pkgs)
  string(APPEND GR_CONFIG_DEPENDENCIES "find_dependency(${_gr_pkg})\n")
endforeach()

install(EXPORT graniteTargets NAMESPACE granite:: FILE graniteTargets.cmake
  DESTINATION ${GR_CMAKE_INSTALL_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/graniteConfig.cmake.in
  ${CMAKE_BINARY_DIR}/cmake/graniteConfig.cmake
  INSTALL_DESTINATION ${GR_CMAKE_INSTALL_DIR}
  PATH_VARS GR_PLUGIN_INSTALL_SUBDIR GR_INCLUDE_INSTALL_DIR)
# 0.x: any 0.y satisfies find_package(granite 0.x); the plugin ABI has its own version check
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/graniteConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cmake/graniteConfig.cmake
  ${CMAKE_BINARY_DIR}/cmake/graniteConfigVersion.cmake DESTINATION ${GR_CMAKE_INSTALL_DIR})

# pkg-config: prefix from the .pc file's own folder (pcfiledir), not the configure-time one
file(RELATIVE_PATH GR_PC_PREFIX_REL ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" GR_PC_PREFIX_REL "${GR_PC_PREFIX_REL}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/granite.pc.in ${CMAKE_BINARY_DIR}/cmake/granite.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/cmake/granite.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
