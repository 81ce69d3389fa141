# The plain classes behind the util stages, shared by the plugin and its tests.
add_library(mspipe_util_lib OBJECT signal.cpp running_statistics.cpp)
target_link_libraries(mspipe_util_lib PUBLIC mspipe_core)
target_include_directories(mspipe_util_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(mspipe_util_lib PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_util_lib PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

mspipe_add_plugin(util
  SOURCES plugin.cpp signal_source.cpp passthrough.cpp statistics.cpp write_csv.cpp $<TARGET_OBJECTS:mspipe_util_lib>)
target_include_directories(mspipe_util PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(MSPIPE_BUILD_TESTS)
  add_executable(mspipe_util_tests tests/test_signal.cpp tests/test_running_statistics.cpp
                                   $<TARGET_OBJECTS:mspipe_util_lib>)
  target_link_libraries(mspipe_util_tests PRIVATE mspipe_util_lib GTest::gtest_main)
  target_compile_options(mspipe_util_tests PRIVATE ${MSPIPE_WARNINGS})
  gtest_discover_tests(mspipe_util_tests DISCOVERY_TIMEOUT 30)
  # The stages themselves, through the stage harness.
  add_executable(mspipe_util_stage_tests tests/test_util_stages.cpp signal_source.cpp passthrough.cpp statistics.cpp
                                         write_csv.cpp $<TARGET_OBJECTS:mspipe_util_lib>)
  target_include_directories(mspipe_util_stage_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mspipe_util_stage_tests PRIVATE mspipe_util_lib mspipe::testing GTest::gtest_main)
  target_compile_options(mspipe_util_stage_tests PRIVATE ${MSPIPE_WARNINGS})
  gtest_discover_tests(mspipe_util_stage_tests DISCOVERY_TIMEOUT 30)
endif()
