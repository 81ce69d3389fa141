# The synthetic endoscopic scene: plain renderer code (one concept per file),
# the library mspipe::synthetic_scene. Its stage adapter
# (synthetic_endoscope_stage.cpp) is built into mspipe_sensors.so; tests and
# benchmarks of other parts render their data by linking the library.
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
  ${CMAKE_CURRENT_SOURCE_DIR}/interruptions.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_endoscope.cpp)

add_library(mspipe_synthetic_scene STATIC ${MSPIPE_SYNTHETIC_SOURCES})
add_library(mspipe::synthetic_scene ALIAS mspipe_synthetic_scene)
target_link_libraries(mspipe_synthetic_scene PUBLIC mspipe_core opencv_imgproc opencv_imgcodecs opencv_calib3d
                      ${PCL_COMMON_LIBRARIES})
target_include_directories(mspipe_synthetic_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# SYSTEM: PCL 1.13 headers are not -Wpedantic clean.
target_include_directories(mspipe_synthetic_scene SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_options(mspipe_synthetic_scene PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_synthetic_scene PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

if(MSPIPE_BUILD_TESTS)
  add_executable(mspipe_synthetic_tests
    tests/test_rasterizer.cpp
    tests/test_scene.cpp
    tests/test_synthetic_endoscope.cpp
    tests/test_catheter.cpp
    tests/test_interruptions.cpp
    tests/test_realism_ideal.cpp
    tests/test_realism.cpp
    tests/test_doc_figures.cpp)
  target_link_libraries(mspipe_synthetic_tests PRIVATE mspipe::synthetic_scene GTest::gtest_main ${PCL_LIBRARIES})
  target_compile_definitions(mspipe_synthetic_tests PRIVATE MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
  target_compile_options(mspipe_synthetic_tests PRIVATE ${MSPIPE_WARNINGS})
  gtest_discover_tests(mspipe_synthetic_tests DISCOVERY_TIMEOUT 60)
endif()
