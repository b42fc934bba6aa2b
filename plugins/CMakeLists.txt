# Every plugin is a MODULE with hidden visibility: gr_plugin_query is its only export.
# All land in one folder of the build tree, which the loader searches first.
function(gr_add_plugin name src)
  add_library(gr_${name} MODULE ${src})
  target_include_directories(gr_${name} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  set_target_properties(gr_${name} PROPERTIES
    PREFIX "" OUTPUT_NAME "gr_${name}"
    C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${GR_PLUGIN_BUILD_DIR})
  target_link_libraries(gr_${name} PRIVATE ${MATH_LIB} ${ARGN})
  install(TARGETS gr_${name} LIBRARY DESTINATION ${GR_PLUGIN_INSTALL_SUBDIR})
endfunction()

file(GLOB GR_CONTACT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/contact/*.c)
file(GLOB GR_ROLLING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rolling/*.c)
file(GLOB GR_BOUNDARY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/boundary/*.c)
foreach(src ${GR_CONTACT_SOURCES} ${GR_ROLLING_SOURCES} ${GR_BOUNDARY_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(room ${dir} NAME)
  # GSL is there for plugins that solve for a coefficient at create time (tsuji)
  gr_add_plugin(${room}_${stem} ${src} ${GSL_LIB} ${GSLCBLAS_LIB})
endforeach()
