# Builds the template plugin out of tree against an installed granite.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/granite/is/installed
#   cmake --build build            -> build/template_spring.so
#   ctest --test-dir build         -> granite's conformance checks on it
# With -DGRANITE_USE_PKGCONFIG=ON it finds granite through pkg-config (granite.pc) instead
# of its CMake package; see also Makefile for a build without CMake.
cmake_minimum_required(VERSION 3.18)
project(granite_plugin_template LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
option(GRANITE_USE_PKGCONFIG "Find granite with pkg-config instead of find_package" OFF)

if(NOT GRANITE_USE_PKGCONFIG)
  find_package(granite 0.1 REQUIRED CONFIG)
  message(STATUS "granite ${granite_VERSION} (plugin ABI ${GRANITE_ABI_MAJOR}.${GRANITE_ABI_MINOR}) from ${granite_DIR}")
  # a MODULE named template_spring.so, hidden visibility, linked to granite::plugin
  granite_add_plugin(template_spring template_spring.c)
  set(plugin_dir ${GRANITE_PLUGIN_DIR})
  # CI: `ctest` runs granite's conformance checks on the plugin (granite::conformance)
  enable_testing()
  add_executable(conformance_check conformance_check.c)
  target_link_libraries(conformance_check PRIVATE granite::conformance)
  add_test(NAME conformance COMMAND conformance_check $<TARGET_FILE:template_spring>)
else()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(GRANITE REQUIRED IMPORTED_TARGET granite>=0.1)
  pkg_get_variable(plugin_dir granite plugindir)
  message(STATUS "granite ${GRANITE_VERSION} through pkg-config: ${GRANITE_CFLAGS}")
  add_library(template_spring MODULE template_spring.c)
  # only the include flags: a plugin must not link libgranite
  target_include_directories(template_spring PRIVATE ${GRANITE_INCLUDE_DIRS})
  target_link_libraries(template_spring PRIVATE m)
  set_target_properties(template_spring PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden)
endif()
target_compile_options(template_spring PRIVATE -Wall -Wextra)

# `cmake --install build` puts the plugin beside granite's bundled ones, where every
# granite of that prefix finds it without GRANITE_PLUGIN_PATH.
install(TARGETS template_spring LIBRARY DESTINATION ${plugin_dir})
