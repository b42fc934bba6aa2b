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

# One room per kind, one law per file: plugins/<room>/NAME.c builds gr_<room>_NAME.so, so a
# file's name says which source it came from. A folder that is not a kind is not globbed.
set(GR_PLUGIN_ROOMS normal damping tangential rolling boundary)
set(GR_PLUGIN_SOURCES)
foreach(room ${GR_PLUGIN_ROOMS})
  file(GLOB room_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.c)
  list(APPEND GR_PLUGIN_SOURCES ${room_sources})
endforeach()
foreach(src ${GR_PLUGIN_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(room ${dir} NAME)
  # GSL is there for plugins that solve for a coefficient at create time (tsuji)
  gr_add_plugin(${room}_${stem} ${src} ${GSL_LIB} ${GSLCBLAS_LIB})
endforeach()

# Before the rooms the contact laws were gr_contact_NAME.so. A build tree or an install
# prefix from then would hold each of them twice, which the loader refuses (two normal
# plugins named 'hertz'), so the old files go: now in the build tree, at install time in
# the prefix.
set(GR_OLD_PLUGIN_FILES gr_contact_hertz.so gr_contact_linear.so gr_contact_tsuji.so
    gr_contact_viscous.so gr_contact_coulomb.so)
foreach(old ${GR_OLD_PLUGIN_FILES})
  file(REMOVE ${GR_PLUGIN_BUILD_DIR}/${old})
  install(CODE "file(REMOVE \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${GR_PLUGIN_INSTALL_SUBDIR}/${old}\")")
endforeach()

# GRANITE_BUILTIN_PLUGINS: the same sources compiled into libgranite and registered without
# dlopen, to measure what the shared-object boundary costs (bench/plugin_abi). Each file's
# query function is renamed so that they can share one library.
if(GRANITE_BUILTIN_PLUGINS)
  set(GR_BUILTIN_DECLS "")
  set(GR_BUILTIN_ROWS "")
  foreach(src ${GR_PLUGIN_SOURCES})
    get_filename_component(stem ${src} NAME_WE)
    get_filename_component(dir ${src} DIRECTORY)
    get_filename_component(room ${dir} NAME)
    set(fn gr_builtin_${room}_${stem})
    target_sources(granite_objects PRIVATE ${src})
    set_source_files_properties(${src} TARGET_DIRECTORY granite_objects PROPERTIES
      COMPILE_DEFINITIONS "gr_plugin_query=${fn}")
    string(APPEND GR_BUILTIN_DECLS "const gr_plugin *${fn}(uint32_t index);\n")
    string(APPEND GR_BUILTIN_ROWS "    {${fn}, \"builtin:${room}/${stem}.c\"},\n")
  endforeach()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/builtin_table.c
    "/* generated: plugins compiled into libgranite */\n#include <granite/plugin.h>\n"
    "${GR_BUILTIN_DECLS}"
    "const struct gr_builtin { gr_plugin_query_fn q; const char *file; } gr_builtin_table[] = {\n"
    "${GR_BUILTIN_ROWS}    {0, 0}\n};\n")
  target_sources(granite_objects PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/builtin_table.c)
  target_compile_definitions(granite_objects PRIVATE GR_BUILTIN_PLUGINS=1)
  target_link_libraries(granite PRIVATE ${GSL_LIB} ${GSLCBLAS_LIB})
endif()
