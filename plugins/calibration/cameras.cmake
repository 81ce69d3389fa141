# Camera half of the calibration plugin: chessboard and dot-grid calibration,
# AX=XB hand-eye methods, their stages, tests and canned pipelines.
list(APPEND CALIBRATION_LIBRARY_SOURCES
  calibration_files.cpp
  chessboard_detection.cpp
  camera_calibration.cpp
  dotgrid_detection.cpp
  handeye_methods.cpp)
list(APPEND CALIBRATION_STAGE_SOURCES
  chessboard_stage.cpp
  dotgrid_stage.cpp
  handeye_stage.cpp)
list(APPEND CALIBRATION_TEST_SOURCES
  tests/test_camera_calibration.cpp
  tests/test_camera_dotgrid.cpp
  tests/test_handeye_methods.cpp)

if(MSPIPE_BUILD_TESTS)
  add_test(NAME pipeline_calib_stereo_chessboard
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh --needs-data $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/calib_stereo_chessboard.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/calib_chessboard
      chess.rms_left_px chess.rms_right_px chess.rms_stereo_px chess.ref_fx_diff_pct)
  add_test(NAME pipeline_calib_laparoscope_handeye
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh --needs-data $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/calib_laparoscope_handeye.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/calib_laparoscope
      dots.rms_left_px dots.rms_stereo_px dots.ref_fx_left_diff_pct handeye.ref_rotation_deg
      handeye.ref_translation_mm)
  set_tests_properties(pipeline_calib_stereo_chessboard pipeline_calib_laparoscope_handeye
    PROPERTIES SKIP_RETURN_CODE 77)
endif()
