add_executable(mspipe_core_tests
  test_params.cpp
  test_pipeline.cpp
  test_runner.cpp
  test_artifact.cpp
  test_run_folder.cpp
  test_statistics.cpp
  test_stage_harness.cpp
  $<TARGET_OBJECTS:mspipe_test_stages>)
target_link_libraries(mspipe_core_tests PRIVATE mspipe_core mspipe::testing GTest::gtest_main mspipe_test_support)
target_include_directories(mspipe_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(mspipe_core_tests PRIVATE ${MSPIPE_WARNINGS})
gtest_discover_tests(mspipe_core_tests DISCOVERY_TIMEOUT 30)
