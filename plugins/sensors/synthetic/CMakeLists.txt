# The synthetic endoscopic scene: plain renderer code (one concept per file)
# plus its stage adapter, as an object library linked into mspipe_sensors.so.
set(MSPIPE_SYNTHETIC_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/scene.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/texture.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rasterizer.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/endoscope_motion.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/instruments.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/catheter.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/real_texture.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/shading.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tool_texture.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/camera_effects.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/depth_noise.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematic_noise.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_endoscope.cpp)

add_library(mspipe_sensors_synthetic OBJECT ${MSPIPE_SYNTHETIC_SOURCES} synthetic_endoscope_stage.cpp)
# Every executable that takes these objects links imgcodecs (real textures) and calib3d (distortion) too.
target_link_libraries(mspipe_sensors_synthetic PRIVATE mspipe_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
target_include_directories(mspipe_sensors_synthetic PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# SYSTEM: PCL 1.13 headers are not -Wpedantic clean.
target_include_directories(mspipe_sensors_synthetic SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_options(mspipe_sensors_synthetic PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_sensors_synthetic PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

if(MSPIPE_BUILD_TESTS)
  # The tests link the renderer's sources, not the stage.
  add_executable(mspipe_synthetic_tests
    tests/test_rasterizer.cpp
    tests/test_scene.cpp
    tests/test_synthetic_endoscope.cpp
    tests/test_catheter.cpp
    tests/test_realism_ideal.cpp
    tests/test_realism.cpp
    tests/test_doc_figures.cpp
    ${MSPIPE_SYNTHETIC_SOURCES})
  target_include_directories(mspipe_synthetic_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(mspipe_synthetic_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(mspipe_synthetic_tests PRIVATE mspipe_core GTest::gtest_main opencv_core opencv_imgproc
                        opencv_imgcodecs opencv_calib3d ${PCL_LIBRARIES})
  target_compile_definitions(mspipe_synthetic_tests PRIVATE MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
  target_compile_options(mspipe_synthetic_tests PRIVATE ${MSPIPE_WARNINGS})
  gtest_discover_tests(mspipe_synthetic_tests DISCOVERY_TIMEOUT 60)
endif()
