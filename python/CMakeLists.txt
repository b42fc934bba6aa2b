# The Python package `granite` (ctypes over libgranite's public API; numpy): copied into
# the build tree (build/python/granite, importable with PYTHONPATH=build/python) and
# installed by `cmake --install` into <prefix>/lib/python3/dist-packages/granite. Each copy
# gets a _paths.py saying where its libgranite and study modules are. Its tests run from
# ctest with Debian's interpreter, which owns python3-numpy, python3-pytest, python3-vtk9.
set(GR_PY_SRC ${CMAKE_CURRENT_SOURCE_DIR}/granite)
set(GR_PY_BUILD ${CMAKE_BINARY_DIR}/python/granite)
file(GLOB GR_PY_FILES CONFIGURE_DEPENDS ${GR_PY_SRC}/*.py)
set(GR_PY_COPIES)
foreach(f ${GR_PY_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${GR_PY_BUILD}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${f} ${GR_PY_BUILD}/${name} DEPENDS ${f})
  list(APPEND GR_PY_COPIES ${GR_PY_BUILD}/${name})
endforeach()
file(GENERATE OUTPUT ${GR_PY_BUILD}/_paths.py CONTENT
  "# written by CMake: the build tree's libgranite and study modules\nLIB = '$<TARGET_FILE:granite>'\nSTUDIES = ['$<TARGET_FILE:granite_study_belt_vortex>']\n")
add_custom_target(python_package ALL DEPENDS ${GR_PY_COPIES})

set(GRANITE_PYTHON_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages CACHE STRING
  "where cmake --install puts the Python package, relative to the prefix")
install(FILES ${GR_PY_FILES} DESTINATION ${GRANITE_PYTHON_DIR}/granite)
# the installed copy finds the library relative to itself, so the prefix may move
file(RELATIVE_PATH GR_PY_TO_LIB ${CMAKE_INSTALL_PREFIX}/${GRANITE_PYTHON_DIR}/granite
  ${CMAKE_INSTALL_FULL_LIBDIR})
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/python/install/_paths.py CONTENT
  "# written by CMake: where the installed libgranite and study modules are, from here\nLIB = '${GR_PY_TO_LIB}/$<TARGET_FILE_NAME:granite>'\nSTUDIES = ['${GR_PY_TO_LIB}/granite/studies/$<TARGET_FILE_NAME:granite_study_belt_vortex>']\n")
install(FILES ${CMAKE_BINARY_DIR}/python/install/_paths.py
  DESTINATION ${GRANITE_PYTHON_DIR}/granite)

# Debian's packages belong to /usr/bin/python3; the `python3` first on PATH may be another
# interpreter without them, so the tests name the one they need
set(GRANITE_PYTHON /usr/bin/python3 CACHE FILEPATH "the interpreter of the Python tests")
if(GRANITE_TESTS)
  execute_process(COMMAND ${GRANITE_PYTHON} -c "import numpy, pytest"
    RESULT_VARIABLE GR_PY_OK OUTPUT_QUIET ERROR_QUIET)
  if(NOT GR_PY_OK EQUAL 0)
    message(FATAL_ERROR "the Python tests need ${GRANITE_PYTHON} with numpy and pytest: "
      "install the Debian packages python3-numpy python3-pytest python3-vtk9 (apt-get "
      "install python3-numpy python3-pytest python3-vtk9), or configure with "
      "-DGRANITE_PYTHON=/path/to/python3 or -DGRANITE_TESTS=OFF")
  endif()
  add_test(NAME test_python COMMAND ${GRANITE_PYTHON} -m pytest -q -p no:cacheprovider
    ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  # labelled python: the sanitizer pass of .ci/test leaves it out (an ASan libgranite cannot
  # be loaded into an interpreter built without ASan)
  set_tests_properties(test_python PROPERTIES LABELS python TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;GRANITE_CLI=$<TARGET_FILE:granite_cli>;GRANITE_SOURCE_DIR=${PROJECT_SOURCE_DIR};GRANITE_PLUGIN_PATH=;LTDL_LIBRARY_PATH=;PYTHONDONTWRITEBYTECODE=1")
endif()
