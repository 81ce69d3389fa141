# Calibration stages. Two source lists fill the plugin (each .cmake appends to
# CALIBRATION_LIBRARY_SOURCES, CALIBRATION_STAGE_SOURCES and
# CALIBRATION_TEST_SOURCES, paths relative to this folder):
#   cameras.cmake: chessboard, dot grid, hand-eye (AX=XB methods), camera pipelines
#   frames.cmake:  ArUco, board frames, point-based hand-eye, tool tip, ToF-RGB, dVRK simulation
set(CALIBRATION_LIBRARY_SOURCES)
set(CALIBRATION_STAGE_SOURCES)
set(CALIBRATION_TEST_SOURCES)
include(${CMAKE_CURRENT_SOURCE_DIR}/cameras.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/frames.cmake OPTIONAL)

set(CALIBRATION_LIBRARIES opencv_calib3d opencv_imgproc opencv_imgcodecs opencv_features2d opencv_aruco)

mspipe_add_plugin(calibration
  SOURCES plugin.cpp ${CALIBRATION_STAGE_SOURCES} ${CALIBRATION_LIBRARY_SOURCES}
  LIBRARIES ${CALIBRATION_LIBRARIES})
target_include_directories(mspipe_calibration PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(MSPIPE_BUILD_TESTS AND CALIBRATION_TEST_SOURCES)
  add_executable(mspipe_calibration_tests ${CALIBRATION_TEST_SOURCES} ${CALIBRATION_LIBRARY_SOURCES})
  target_include_directories(mspipe_calibration_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mspipe_calibration_tests PRIVATE mspipe_core GTest::gtest_main ${CALIBRATION_LIBRARIES})
  target_compile_options(mspipe_calibration_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_calibration_tests PRIVATE MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
  gtest_discover_tests(mspipe_calibration_tests DISCOVERY_TIMEOUT 60)
endif()

# Issue 24: a folder with unpaired views and a garbage reference file are data errors (65) naming the file.
foreach(_case unpaired garbage_reference)
  add_test(NAME reliability_calib_${_case}
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/calib_bad_folders.sh ${_case} $<TARGET_FILE:mspipe>
            ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/pipeline_runs/reliability_calib_${_case})
  set_tests_properties(reliability_calib_${_case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
