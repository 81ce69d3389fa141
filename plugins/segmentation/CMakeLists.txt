# Segmentation and tracking (issue 7): instrument masks by colour purity, a
# semantic network run with OpenCV's dnn, label masks, template and instrument
# tracking, peg-and-ring detection. A plain library shared by the plugin, its
# tests and the benchmark, plus one small stage adapter per stage type. The
# PCL-heavy templates live in peg_ring.cpp only.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs dnn video)
find_package(PCL 1.10 REQUIRED COMPONENTS common search kdtree filters features sample_consensus segmentation)

set(SEGMENTATION_OPENCV opencv_core opencv_imgproc opencv_imgcodecs opencv_dnn opencv_video)
set(SEGMENTATION_PCL ${PCL_COMMON_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
    ${PCL_FEATURES_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES})

add_library(mspipe_segmentation_lib OBJECT
  colour_purity.cpp
  segmentation_metrics.cpp
  label_table.cpp
  dataset_labels.cpp
  semantic_segmenter.cpp
  template_tracker.cpp
  instrument_tracker.cpp
  peg_ring.cpp
  torus_fit.cpp)
target_link_libraries(mspipe_segmentation_lib PUBLIC mspipe_core ${SEGMENTATION_OPENCV} ${SEGMENTATION_PCL})
target_include_directories(mspipe_segmentation_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# SYSTEM: PCL 1.13 headers are not -Wpedantic clean.
target_include_directories(mspipe_segmentation_lib SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_options(mspipe_segmentation_lib PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_segmentation_lib PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

mspipe_add_plugin(segmentation
  SOURCES plugin.cpp
          instruments_stage.cpp
          semantic_stage.cpp
          labels_to_mask_stage.cpp
          write_masks_stage.cpp
          track_template_stage.cpp
          track_instrument_stage.cpp
          peg_ring_stage.cpp
          $<TARGET_OBJECTS:mspipe_segmentation_lib>
  LIBRARIES ${SEGMENTATION_OPENCV} ${SEGMENTATION_PCL})
target_include_directories(mspipe_segmentation PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mspipe_segmentation SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
set(SEGMENTATION_MODELS models/surgical_labels.txt models/surgical_unet.onnx models/endoscapes_unet.onnx
                        models/endoscapes_unet_labels.txt)
install(FILES ${SEGMENTATION_MODELS} DESTINATION ${CMAKE_INSTALL_DATADIR}/mspipe/models)
# The build tree has the installed layout: pipelines name the models ${MSPIPE_DATA}/models/...
list(TRANSFORM SEGMENTATION_MODELS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_custom_command(TARGET mspipe_segmentation POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/mspipe/models
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${SEGMENTATION_MODELS} ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/mspipe/models/
  COMMENT "Copying the segmentation models next to the build's plugins")
install(DIRECTORY models/datasets DESTINATION ${CMAKE_INSTALL_DATADIR}/mspipe/models)

if(MSPIPE_BUILD_TESTS)
  # The tests render their data with the synthetic scene's objects.
  add_executable(mspipe_segmentation_tests
    tests/test_colour_purity.cpp
    tests/test_labels.cpp
    tests/test_semantic.cpp
    tests/test_template_tracker.cpp
    tests/test_instrument_tracker.cpp
    tests/test_peg_ring.cpp
    tests/test_torus_fit.cpp
    $<TARGET_OBJECTS:mspipe_segmentation_lib>)
  target_include_directories(mspipe_segmentation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mspipe_segmentation_tests PRIVATE mspipe_segmentation_lib mspipe::synthetic_scene
                        GTest::gtest_main)
  target_compile_options(mspipe_segmentation_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_segmentation_tests PRIVATE
    MSPIPE_SEGMENTATION_MODELS="${CMAKE_CURRENT_SOURCE_DIR}/models")
  gtest_discover_tests(mspipe_segmentation_tests DISCOVERY_TIMEOUT 60)

  # pipelines/segment_images.yaml run by the mspipe command, as users run it.
  add_executable(mspipe_segment_images_tests tests/test_segment_images.cpp $<TARGET_OBJECTS:mspipe_segmentation_lib>)
  target_include_directories(mspipe_segment_images_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mspipe_segment_images_tests PRIVATE mspipe_segmentation_lib mspipe_test_support yaml-cpp
                        GTest::gtest_main)
  target_compile_options(mspipe_segment_images_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_segment_images_tests PRIVATE MSPIPE_BIN="$<TARGET_FILE:mspipe>"
                             MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(mspipe_segment_images_tests mspipe mspipe_segmentation mspipe_sensors)
  gtest_discover_tests(mspipe_segment_images_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

  # Canned pipelines on the synthetic scene, with the metrics each must write.
  # Bounds below the values of one run (segment_synthetic: colour IoU 0.866, network mean 0.882, instrument
  # 0.983, bladder 0.947; track_synthetic: tracked fraction 1.0), which a broken stage would not meet.
  set(SEGMENTATION_PIPELINE_KEYS_segment_synthetic colour.iou>=0.65 colour.precision semantic.miou>=0.66
      semantic.instrument_iou>=0.74 semantic.iou.bladder>=0.7 dynamic.mask_fraction track.mean_features)
  set(SEGMENTATION_PIPELINE_KEYS_track_synthetic template.tracked_fraction>=0.75 template.detections template.losses)
  foreach(name segment_synthetic track_synthetic)
    add_test(NAME pipeline_${name}
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
        ${CMAKE_SOURCE_DIR}/pipelines/${name}.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/${name}
        ${SEGMENTATION_PIPELINE_KEYS_${name}})
  endforeach()
endif()

if(MSPIPE_BUILD_BENCH)
  # Figures of docs/segmentation.md: IoU, per-class IoU, tracking and peg-ring
  # errors and the time per frame of each method.
  add_executable(mspipe_bench_segmentation ${CMAKE_SOURCE_DIR}/bench/segmentation_bench.cpp
    $<TARGET_OBJECTS:mspipe_segmentation_lib>)
  target_include_directories(mspipe_bench_segmentation PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(mspipe_bench_segmentation PRIVATE mspipe_segmentation_lib mspipe::synthetic_scene)
  target_compile_options(mspipe_bench_segmentation PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_bench_segmentation PRIVATE
    MSPIPE_SEGMENTATION_MODELS="${CMAKE_CURRENT_SOURCE_DIR}/models")

  # Figures on real frames (../shared/data/surgical_images): the networks and colour purity per video.
  add_executable(mspipe_bench_real_segmentation ${CMAKE_SOURCE_DIR}/bench/real_segmentation_bench.cpp
    $<TARGET_OBJECTS:mspipe_segmentation_lib>)
  target_include_directories(mspipe_bench_real_segmentation PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mspipe_bench_real_segmentation PRIVATE mspipe_segmentation_lib mspipe::synthetic_scene
                        opencv_calib3d yaml-cpp)
  target_compile_options(mspipe_bench_real_segmentation PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_bench_real_segmentation PRIVATE
    MSPIPE_SEGMENTATION_MODELS="${CMAKE_CURRENT_SOURCE_DIR}/models")
endif()
