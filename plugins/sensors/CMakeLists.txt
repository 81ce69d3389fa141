# Plain reader/writer/fusion code, shared by the plugin and its tests.
add_library(mspipe_sensors_lib OBJECT
  euroc_dataset.cpp
  frame_recorder.cpp
  image_sequence.cpp
  recording_metadata.cpp
  rectifier.cpp
  sequence_source.cpp
  tof_stereo_fusion.cpp
  tum_rgbd_dataset.cpp
  video_sequence.cpp)
target_link_libraries(mspipe_sensors_lib PUBLIC mspipe_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d)
target_include_directories(mspipe_sensors_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mspipe_sensors_lib SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_options(mspipe_sensors_lib PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_sensors_lib PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# The synthetic endoscopic scene: its own library (mspipe::synthetic_scene) and tests.
add_subdirectory(synthetic)

mspipe_add_plugin(sensors
  SOURCES plugin.cpp
          euroc_source.cpp
          images_source.cpp
          record_stage.cpp
          tof_stereo_fusion_stage.cpp
          tum_rgbd_source.cpp
          video_source.cpp
          synthetic/synthetic_endoscope_stage.cpp
          $<TARGET_OBJECTS:mspipe_sensors_lib>
  LIBRARIES mspipe::synthetic_scene opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d
            ${PCL_COMMON_LIBRARIES})
target_include_directories(mspipe_sensors PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mspipe_sensors SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

if(MSPIPE_BUILD_TESTS)
  add_executable(mspipe_sensors_tests
    tests/test_datasets.cpp
    tests/test_recorder.cpp
    tests/test_tof_fusion.cpp
    $<TARGET_OBJECTS:mspipe_sensors_lib>)
  target_link_libraries(mspipe_sensors_tests PRIVATE mspipe_sensors_lib GTest::gtest_main ${PCL_COMMON_LIBRARIES} mspipe_test_support)
  target_compile_options(mspipe_sensors_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_sensors_tests PRIVATE MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
  gtest_discover_tests(mspipe_sensors_tests DISCOVERY_TIMEOUT 60)
endif()
