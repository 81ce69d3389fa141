# mspipe_add_plugin(NAME
#                   SOURCES src1.cpp ...
#                   [LIBRARIES lib ...]
#                   [OUTPUT_DIRECTORY dir]   # default: the build's plugin folder
#                   [NO_INSTALL])
#
# Builds a stage plugin: a shared object named mspipe_NAME.so with hidden
# visibility, so only its entry symbol (MSPIPE_PLUGIN) is exported. Works in the
# mspipe tree and, after find_package(mspipe), out of it. `cmake --install`
# puts it in PREFIX/lib/mspipe/plugins: mspipe's own plugin folder when PREFIX
# is mspipe's, else a folder to name in MSPIPE_PLUGIN_PATH.
function(mspipe_add_plugin name)
  cmake_parse_arguments(P "NO_INSTALL" "OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT P_SOURCES)
    message(FATAL_ERROR "mspipe_add_plugin(${name}): SOURCES is empty")
  endif()
  # A stage runs per frame: an unoptimised build is 5-20 times slower, which
  # nobody should get without a word.
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    message(WARNING "mspipe_add_plugin(${name}): CMAKE_BUILD_TYPE is not set, so the plugin is built without "
                    "optimisation; configure with -DCMAKE_BUILD_TYPE=Release (or RelWithDebInfo)")
  endif()
  set(target mspipe_${name})
  add_library(${target} MODULE ${P_SOURCES})
  if(TARGET mspipe_core)
    target_link_libraries(${target} PRIVATE mspipe_core)
  else()
    target_link_libraries(${target} PRIVATE mspipe::core)
  endif()
  target_link_libraries(${target} PRIVATE ${P_LIBRARIES})
  if(MSPIPE_WARNINGS)
    target_compile_options(${target} PRIVATE ${MSPIPE_WARNINGS})
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(P_OUTPUT_DIRECTORY)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${P_OUTPUT_DIRECTORY})
  elseif(MSPIPE_PLUGIN_OUTPUT_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MSPIPE_PLUGIN_OUTPUT_DIR})
  endif()
  if(NOT P_NO_INSTALL AND MSPIPE_PLUGIN_SUBDIR)
    install(TARGETS ${target} LIBRARY DESTINATION ${MSPIPE_PLUGIN_SUBDIR})
  endif()
endfunction()
