# mspipe_core: the Stage API, the payload types, plugin loading, pipeline
# parsing/validation and the scheduler. Plugins and the CLI link it.
add_library(mspipe_core SHARED
  src/artifact.cpp
  src/calibration_yaml.cpp
  src/diagnostics.cpp
  src/error.cpp
  src/extension.cpp
  src/opencv_storage.cpp
  src/option_binder.cpp
  src/params.cpp
  src/pipeline.cpp
  src/registry.cpp
  src/run_folder.cpp
  src/runner.cpp
  src/stage.cpp
  src/statistics.cpp
  src/text_lines.cpp
  src/yaml_checks.cpp
  src/tum.cpp)
add_library(mspipe::core ALIAS mspipe_core)
set_target_properties(mspipe_core PROPERTIES
  OUTPUT_NAME mspipe_core
  EXPORT_NAME core
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  INSTALL_RPATH "$ORIGIN")
target_include_directories(mspipe_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(mspipe_core PUBLIC cxx_std_17)
target_compile_definitions(mspipe_core PUBLIC BOOST_DLL_USE_STD_FS
  PRIVATE MSPIPE_PLUGIN_SUBDIR="${MSPIPE_PLUGIN_SUBDIR}")
target_link_libraries(mspipe_core
  PUBLIC Eigen3::Eigen opencv_core Boost::headers Threads::Threads
  PRIVATE yaml-cpp ${CMAKE_DL_LIBS})
target_compile_options(mspipe_core PRIVATE ${MSPIPE_WARNINGS})

# mspipe_testing: the stage test harness (mspipe/testing/stage_harness.hpp),
# installed for third parties' stage tests.
add_library(mspipe_stage_testing SHARED src/testing/stage_harness.cpp)
add_library(mspipe::testing ALIAS mspipe_stage_testing)
set_target_properties(mspipe_stage_testing PROPERTIES
  OUTPUT_NAME mspipe_stage_testing
  EXPORT_NAME testing
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  INSTALL_RPATH "$ORIGIN")
target_link_libraries(mspipe_stage_testing PUBLIC mspipe_core)
target_compile_options(mspipe_stage_testing PRIVATE ${MSPIPE_WARNINGS})

install(TARGETS mspipe_core mspipe_stage_testing EXPORT mspipeTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/mspipe DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
