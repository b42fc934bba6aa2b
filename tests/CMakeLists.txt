# Every tests/<part>/test_*.c is a cmocka executable registered with ctest; every
# tests/fixtures/plugins/*.c is a plugin module built into its own folder
# (${CMAKE_BINARY_DIR}/tests/plugins/<stem>/) so a test can put exactly it on the path.
# Tests go through the front doors: the CLI, scenario files, libgranite's public API. The
# fuzz regression test replays the white-box harnesses, so it alone links the static
# library with every symbol (gr_test_support_internal).
foreach(kind "" _internal)
  add_library(gr_test_support${kind} STATIC support.c)
  # the CLI's header for its exit codes, which the tests assert
  target_include_directories(gr_test_support${kind} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
    ${PROJECT_SOURCE_DIR}/tools/granite ${CMOCKA_INCLUDE})
  target_compile_definitions(gr_test_support${kind} PUBLIC
    GR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GR_BINARY_DIR="${CMAKE_BINARY_DIR}"
    GR_CLI="$<TARGET_FILE:granite_cli>"
    GR_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins")
endforeach()
# the study too: tests of the paper's scenes offer it as the CLI does
target_link_libraries(gr_test_support PUBLIC granite granite_belt_vortex ${CMOCKA_LIB} ${MATH_LIB})
target_link_libraries(gr_test_support_internal PUBLIC granite_internal ${CMOCKA_LIB} ${MATH_LIB})

file(GLOB GR_FIXTURE_PLUGINS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/plugins/*.c)
set(GR_FIXTURE_TARGETS)
foreach(src ${GR_FIXTURE_PLUGINS})
  get_filename_component(stem ${src} NAME_WE)
  add_library(fixture_${stem} MODULE ${src})
  target_include_directories(fixture_${stem} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  set_target_properties(fixture_${stem} PROPERTIES PREFIX "" OUTPUT_NAME "${stem}"
    C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/plugins/${stem})
  target_link_libraries(fixture_${stem} PRIVATE ${MATH_LIB})
  list(APPEND GR_FIXTURE_TARGETS fixture_${stem})
endforeach()

# one folder per layer or part: engine, plugins, host, scene, io, tools, study, layers, fuzz
file(GLOB GR_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.c)
foreach(src ${GR_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  add_executable(${stem} ${src})
  if(stem STREQUAL "test_fuzz_regressions")
    target_link_libraries(${stem} PRIVATE gr_test_support_internal)
  else()
    target_link_libraries(${stem} PRIVATE gr_test_support)
  endif()
  if(GR_FIXTURE_TARGETS)
    add_dependencies(${stem} ${GR_FIXTURE_TARGETS})
  endif()
  add_dependencies(${stem} granite_cli)
  add_test(NAME ${stem} COMMAND ${stem})
  # plugins are found through the build tree, never through the user's environment
  set_tests_properties(${stem} PROPERTIES
    ENVIRONMENT "GRANITE_PLUGIN_PATH=;LTDL_LIBRARY_PATH=;CMOCKA_MESSAGE_OUTPUT=stdout"
    TIMEOUT 600)
endforeach()

# not a test: rewrites the checkpoint fuzzer's seeds (tests/fuzz/make_seeds.c says when)
add_executable(fuzz_make_seeds fuzz/make_seeds.c)
target_link_libraries(fuzz_make_seeds PRIVATE granite_internal ${MATH_LIB})

# test_stability's 50 000-particle case (1 s under the belts, a few minutes) is its own
# ctest, labelled slow: the sanitizer pass of .ci/test leaves it out (-LE slow)
add_test(NAME test_stability_dense COMMAND test_stability --dense)
set_tests_properties(test_stability_dense PROPERTIES LABELS slow TIMEOUT 900
  ENVIRONMENT "GRANITE_PLUGIN_PATH=;LTDL_LIBRARY_PATH=;CMOCKA_MESSAGE_OUTPUT=stdout")

# docs/scenario.md is `granite keys`, the validator's key table: regenerate it and compare
add_test(NAME scenario_keys_doc COMMAND sh -c
  "\"$<TARGET_FILE:granite_cli>\" keys | diff -u \"${PROJECT_SOURCE_DIR}/docs/scenario.md\" - || { echo 'docs/scenario.md differs from granite keys: regenerate it with granite keys > docs/scenario.md'; exit 1; }")
