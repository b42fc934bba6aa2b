cmake_minimum_required(VERSION 3.18)
project(granite VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(GRANITE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRANITE_TESTS "Build the test suite" ON)
option(GRANITE_BUILTIN_PLUGINS "Compile the bundled plugins into libgranite (no dlopen; for bench/plugin_abi)" OFF)

# -fno-math-errno: sqrt becomes one instruction; nothing reads errno after math calls.
# -fno-trapping-math: nothing reads the floating-point exception flags either, and without
# it GCC will not turn the contact loops' selects into vector code (docs/performance.md).
# -fopenmp-simd: the '#pragma omp simd' hints only (no OpenMP runtime, no threads): they
# let GCC vectorise loops that reduce to a largest value, which it otherwise keeps scalar.
add_compile_options(-Wall -Wextra -Werror -D_XOPEN_SOURCE=700 -fno-math-errno
                    -fno-trapping-math -fopenmp-simd)
# ...and hints stay hints: clang reports a simd loop it could not vectorise (as under the
# fuzzers' instrumentation) as a warning, which -Werror would make an error
if(CMAKE_C_COMPILER_ID MATCHES "Clang")
  add_compile_options(-Wno-pass-failed)
endif()
# GRANITE_NATIVE: code for this machine's CPU (AVX2/AVX-512 where it has them); measured
# 16 % faster on the peer scene (docs/performance.md), but the binaries may not run on an
# older CPU, so it is off by default and for packages
option(GRANITE_NATIVE "Compile for this machine's CPU (-march=native)" OFF)
if(GRANITE_NATIVE)
  add_compile_options(-march=native)
endif()
# The default build keeps its debug info but optimises like Release: -O3 vectorises the
# plugin batches, which -O2 leaves scalar (measured in docs/performance.md).
add_compile_options($<$<CONFIG:RelWithDebInfo>:-O3>)
# GRANITE_FUZZ (clang only): libFuzzer harnesses under tests/fuzz, with the whole build
# instrumented for coverage and ASan + UBSan; .ci/fuzz builds and runs them
option(GRANITE_FUZZ "Build the libFuzzer harnesses (tests/fuzz; needs clang)" OFF)
if(GRANITE_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRANITE_FUZZ needs clang (configure with CC=clang)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GRANITE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(PkgConfig)

# Each dependency is a Debian 12 package; a missing one stops here and names it.
function(gr_require_lib var header lib pkg)
  find_path(${var}_INCLUDE ${header})
  find_library(${var}_LIB ${lib})
  if(NOT ${var}_INCLUDE OR NOT ${var}_LIB)
    message(FATAL_ERROR "granite needs ${header} / lib${lib}: install the Debian package '${pkg}' "
                        "(apt-get install ${pkg})")
  endif()
endfunction()
gr_require_lib(LTDL ltdl.h ltdl libltdl-dev)
gr_require_lib(GSL gsl/gsl_errno.h gsl libgsl-dev)
gr_require_lib(GSLCBLAS gsl/gsl_cblas.h gslcblas libgsl-dev)
gr_require_lib(CONFIG libconfig.h config libconfig-dev)
# the figures (the study's, granite ab's, the accuracy bench's): PLplot through pkg-config,
# its PNGs by the cairo driver (plplot-driver-cairo, checked when a figure is written)
pkg_check_modules(PLPLOT plplot)
if(NOT PLPLOT_FOUND)
  message(FATAL_ERROR "granite needs PLplot: install the Debian packages 'libplplot-dev' and "
                      "'plplot-driver-cairo' (apt-get install libplplot-dev plplot-driver-cairo)")
endif()
gr_require_lib(ZLIB zlib.h z zlib1g-dev)
find_library(MATH_LIB m)

set(GR_PLUGIN_BUILD_DIR ${CMAKE_BINARY_DIR}/plugins)
set(GR_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_FULL_LIBDIR}/granite/plugins)
# Install rules take the prefix-relative form, so `cmake --install --prefix P` puts plugins
# under P; the loader finds them relative to libgranite or the executable (see loader.c).
set(GR_PLUGIN_INSTALL_SUBDIR ${CMAKE_INSTALL_LIBDIR}/granite/plugins)
file(RELATIVE_PATH GR_PLUGIN_REL_LIBDIR ${CMAKE_INSTALL_FULL_LIBDIR} ${GR_PLUGIN_INSTALL_DIR})
file(RELATIVE_PATH GR_PLUGIN_REL_BINDIR ${CMAKE_INSTALL_FULL_BINDIR} ${GR_PLUGIN_INSTALL_DIR})
file(RELATIVE_PATH GR_LIB_REL_BINDIR ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})

# layers, bottom up (docs/architecture.md): libgranite, the plugins, the studies, the tools
add_subdirectory(src)
add_subdirectory(plugins)
add_subdirectory(studies/belt_vortex)
add_subdirectory(tools/conformance)
add_subdirectory(tools/granite)
if(GRANITE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
# Benchmarks (not tests, not in ctest): each bench/<name>/CMakeLists.txt adds its own targets
option(GRANITE_BENCH "Build the benchmark drivers under bench/" ON)
if(GRANITE_BENCH)
  file(GLOB GR_BENCH_LISTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*/CMakeLists.txt)
  foreach(list ${GR_BENCH_LISTS})
    get_filename_component(dir ${list} DIRECTORY)
    add_subdirectory(${dir})
  endforeach()
endif()
include(cmake/package.cmake)   # graniteConfig.cmake, granite.pc: the plugin SDK
# the include directions of the layers (docs/architecture.md): an upward include fails the build
add_custom_target(check_layers ALL COMMAND bash ${PROJECT_SOURCE_DIR}/.ci/layers ${PROJECT_SOURCE_DIR}
  COMMENT "include directions of the layers" VERBATIM)
if(GRANITE_TESTS)
  gr_require_lib(CMOCKA cmocka.h cmocka libcmocka-dev)
  enable_testing()
  add_subdirectory(tests)
endif()
# the Python package over the public API, and its tests (python/CMakeLists.txt)
add_subdirectory(python)
