# Evaluation stages. The metrics are a plain library (association, alignment,
# ATE/RPE, plot), tested without the framework; trajectory_stage.cpp adapts it.
set(MSPIPE_EVAL_LIBRARY_SOURCES
  trajectory_association.cpp
  trajectory_alignment.cpp
  trajectory_metrics.cpp
  trajectory_plot.cpp)

mspipe_add_plugin(eval
  SOURCES plugin.cpp ${MSPIPE_EVAL_LIBRARY_SOURCES} trajectory_stage.cpp
  LIBRARIES opencv_imgproc opencv_imgcodecs)

if(MSPIPE_BUILD_TESTS)
  list(TRANSFORM MSPIPE_EVAL_LIBRARY_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
  add_executable(mspipe_eval_tests
    tests/test_association.cpp
    tests/test_alignment_metrics.cpp
    tests/test_tum_reference.cpp
    tests/test_plot.cpp
    ${MSPIPE_EVAL_LIBRARY_SOURCES})
  target_include_directories(mspipe_eval_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mspipe_eval_tests PRIVATE mspipe_core GTest::gtest_main opencv_imgproc opencv_imgcodecs)
  target_compile_options(mspipe_eval_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_eval_tests PRIVATE MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
  gtest_discover_tests(mspipe_eval_tests DISCOVERY_TIMEOUT 60)
  # An estimate too poorly tracked for an ATE (4 frames: the monocular SLAM never initialises) is a failed
  # quality gate with the tracking metrics (exit 3), not a data error (exit 65).
  add_test(NAME pipeline_eval_untracked_estimate
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/expect_exit.sh 3 $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/medical_slam_synthetic.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/eval_untracked_estimate
      ate.estimate_poses=0 ate.tracked_fraction=0 slam.initializations=0 -- --set frames=4)
endif()

# Issue 24: an evaluation whose estimate stream ended empty said "connect the 'estimate' input" and exit 78.
add_test(NAME reliability_eval_empty_estimate_stream
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/expect_error.sh 65 "nothing arrived on 'estimate' or 'poses'"
          -- $<TARGET_FILE:mspipe> run ${CMAKE_SOURCE_DIR}/pipelines/demo.yaml --set frames=0
          --out ${CMAKE_BINARY_DIR}/pipeline_runs/reliability_eval_empty --quiet)
set_tests_properties(reliability_eval_empty_estimate_stream PROPERTIES TIMEOUT 120)
