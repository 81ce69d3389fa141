# The frames half of the calibration plugin (see CMakeLists.txt): ArUco board,
# board frames, point-based hand-eye, ToF tool tip, ToF-to-RGB extrinsics and
# the dVRK simulation.
list(APPEND CALIBRATION_LIBRARY_SOURCES
  board_frame.cpp
  point_handeye.cpp
  aruco_board.cpp
  tooltip_calibration.cpp
  tof_rgb_extrinsics.cpp
  dvrk_simulation.cpp)
list(APPEND CALIBRATION_STAGE_SOURCES
  aruco_stage.cpp
  board_frame_stage.cpp
  tooltip_stage.cpp
  tof_rgb_extrinsics_stage.cpp
  dvrk_simulation_stage.cpp)
list(APPEND CALIBRATION_TEST_SOURCES
  tests/test_frames_point_handeye.cpp
  tests/test_frames_aruco_tooltip.cpp
  tests/test_frames_dvrk.cpp)

if(MSPIPE_BUILD_TESTS)
  add_test(NAME pipeline_calib_dvrk_simulation
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/calib_dvrk_simulation.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/dvrk
      dvrk.grasping_point_mean_mm dvrk.grasping_tsai_mean_mm dvrk.dual_r40_point_mean_mm dvrk.spiral_tsai_mean_mm)
  set_tests_properties(pipeline_calib_dvrk_simulation PROPERTIES SKIP_RETURN_CODE 77)
endif()
