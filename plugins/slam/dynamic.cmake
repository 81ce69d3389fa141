# Dynamic-feature filters (dynamic/) and the breathing-motion model.
#
# The code is one object library, mspipe_slam_dynamic, whose objects go into
# mspipe_slam_lib (and so into the plugin) and into its own test executable.
# The built-in filters are listed by builtin_filter_extensions()
# (dynamic/filter_catalog.hpp), which plugin.cpp registers with the plugin:
# that explicit reference keeps them when the plugin links the static library
# (a registration by a static object in an unreferenced member would be dropped).
#
# The tests are a separate executable, mspipe_slam_dynamic_tests: they render
# ground truth with the synthetic scene (its object library and PCL), which
# the other SLAM tests do not need.
find_package(Ceres REQUIRED)

add_library(mspipe_slam_dynamic OBJECT
  dynamic/robust_pose.cpp
  dynamic/homography_ransac.cpp
  dynamic/epipolar_filter.cpp
  dynamic/reprojection_filter.cpp
  dynamic/appearance_filter.cpp
  dynamic/semantic_filter.cpp
  dynamic/flow_filter.cpp
  dynamic/filter_catalog.cpp
  dynamic/filter_stack.cpp
  breathing/breathing_model.cpp
  breathing/ray_breathing_fit.cpp)
target_include_directories(mspipe_slam_dynamic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mspipe_slam_dynamic PUBLIC mspipe_core mspipe_slam_filter_interface opencv_calib3d opencv_video opencv_imgproc opencv_imgcodecs Ceres::ceres)
target_compile_options(mspipe_slam_dynamic PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_slam_dynamic PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

list(APPEND SLAM_LIBRARY_SOURCES $<TARGET_OBJECTS:mspipe_slam_dynamic>)

if(MSPIPE_BUILD_TESTS)
  # Two small plugins that offer filters: the catalog test loads them into a
  # registry to check a filter from another plugin and duplicate names.
  foreach(which a b)
    mspipe_add_plugin(test_filter_${which} SOURCES dynamic/tests/test_filter_library.cpp
      LIBRARIES mspipe_slam_filter_interface
      OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/test_filter_plugins/${which} NO_INSTALL)
    target_compile_definitions(mspipe_test_filter_${which} PRIVATE TEST_FILTER_LIBRARY_${which})
  endforeach()

  add_executable(mspipe_slam_dynamic_tests
    dynamic/tests/synthetic_filter_input.cpp
    dynamic/tests/test_filter_catalog.cpp
    dynamic/tests/test_homography_ransac.cpp
    dynamic/tests/test_epipolar_filter.cpp
    dynamic/tests/test_reprojection_filter.cpp
    dynamic/tests/test_appearance_filter.cpp
    dynamic/tests/test_semantic_filter.cpp
    dynamic/tests/test_flow_filter.cpp
    dynamic/tests/test_filter_stack.cpp
    tests/test_breathing_model.cpp
    tests/test_ray_breathing_fit.cpp
    $<TARGET_OBJECTS:mspipe_slam_dynamic>)
  target_include_directories(mspipe_slam_dynamic_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mspipe_slam_dynamic_tests PRIVATE mspipe_core mspipe_slam_filter_interface mspipe::synthetic_scene opencv_features2d
    opencv_calib3d opencv_video opencv_imgproc opencv_imgcodecs Ceres::ceres ${CMAKE_DL_LIBS} GTest::gtest_main)
  target_compile_options(mspipe_slam_dynamic_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_slam_dynamic_tests PRIVATE
    TEST_FILTER_PLUGIN_A="$<TARGET_FILE:mspipe_test_filter_a>"
    TEST_FILTER_PLUGIN_B="$<TARGET_FILE:mspipe_test_filter_b>")
  add_dependencies(mspipe_slam_dynamic_tests mspipe_test_filter_a mspipe_test_filter_b)
  gtest_discover_tests(mspipe_slam_dynamic_tests DISCOVERY_TIMEOUT 60)
endif()

# The medical SLAM pipeline (issue 8): the default filters on two moving
# instruments must keep the ATE within its gate (exit 3 otherwise) and track
# 90 % of all frames (measured 2026-12-24: 0.913, ATE 0.199 mm; the ATE gate is 2x that).
if(MSPIPE_BUILD_TESTS)
  add_test(NAME pipeline_medical_slam_synthetic
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/medical_slam_synthetic.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/medical_slam_synthetic
      ate.ate_rmse_m ate.ate_percent_of_length slam.tracked_fraction slam.rejected.epipolar slam.rejected.semantic
      segment.time_ms_median slam.tracked_fraction_all>=0.9 ate.ate_rmse_m<=0.0004)
  # Three instruments whose shafts cross the view (18 % of it on average, up to 45 %): unfiltered the ATE is
  # 0.37-1.33 mm, 1.9-7.4x the static scene's; the default filters must keep the mean over seeds 3-5 within the
  # issue's 1.5x static (0.27 mm; static 0.18 mm on average over these seeds), and every run must track at least
  # 70 % of all its frames (a late initialisation hid behind slam.tracked_fraction before). docs/medical-slam.md.
  add_test(NAME pipeline_medical_slam_crossing_instruments
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/mean_over_seeds.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/medical_slam_synthetic.yaml
      ${CMAKE_BINARY_DIR}/pipeline_runs/medical_slam_crossing_instruments "3 4 5" ate.ate_rmse_m 0.00027
      scene.instrument_fraction_mean scene.instrument_fraction_max slam.rejected.semantic
      slam.tracked_fraction_all>=0.7
      -- --set instruments=3 --set instrument_spread=-1 --set max_ate_m=1)
  set_tests_properties(pipeline_medical_slam_crossing_instruments PROPERTIES TIMEOUT 600)
  # The semantic map: labels against the scene's mesh, label-aware registration of the pre-operative model.
  # Measured 2026-12-24: label agreement 0.926, registration TRE 1.89 mm (against the generator's pose),
  # ATE 0.134 mm, tracked_fraction_all 0.913; gated at 0.75x / 2x.
  add_test(NAME pipeline_medical_slam_semantic
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/medical_slam_semantic.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/medical_slam_semantic
      labels.agreement slam.semantic_map.bladder accuracy.tre_rmse_mm ate.ate_rmse_m labels.agreement>=0.7
      accuracy.tre_rmse_mm<=3.8 ate.ate_rmse_m<=0.00027 slam.tracked_fraction_all>=0.7)
  set_tests_properties(pipeline_medical_slam_semantic PROPERTIES TIMEOUT 600)
  # The geometric filters on the real EuRoC micro sequence (no labels). Measured 2026-12-24: ATE 0.687 mm,
  # tracked_fraction_all 1.0, 419 map points, 827 / 184 rejections. The sequence stands still and the estimate
  # that never moves scores 0.66 mm (see pipeline_euroc_stereo): the ATE gate catches wandering, not freezing.
  add_test(NAME pipeline_medical_slam_euroc
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh --needs-data $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/medical_slam_euroc.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/medical_slam_euroc
      ate.ate_rmse_m slam.tracked_fraction slam.rejected.epipolar slam.rejected.reprojection ate.ate_rmse_m<=0.0014
      slam.tracked_fraction_all>=0.8 slam.map_points>=290 slam.rejected.epipolar>=1 slam.rejected.reprojection>=1
      -- --set filters=epipolar,reprojection)
  # --set mode=monocular on a monocular recording (a cam0-only view of the micro sequence, links in the build
  # folder): only cam0 is opened. The map cannot start on a camera standing still (measured: 0 of 40 frames
  # tracked), so the gate is that every frame is read and reaches the SLAM and the tracked fraction is reported.
  add_test(NAME pipeline_medical_slam_euroc_monocular_recording
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/euroc_cam0_only.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/medical_slam_euroc.yaml
      ${CMAKE_BINARY_DIR}/pipeline_runs/medical_slam_euroc_monocular_recording euroc.items>=40 slam.frames>=40
      slam.tracked_fraction ate.tracked_fraction -- --set mode=monocular --set alignment=sim3)
  # --set network=...: the real-trained segmentation runs first and the semantic filter reads its labels (issue 23).
  # Measured 2026-12-24: 40 frames segmented (54 ms each), tracked_fraction_all 1.0, ATE 1.12 mm; a network
  # trained on surgery flags about half the features of this machine hall (20304 rejections), and the stack
  # keeps the pose's support (filter_degraded_frames 0).
  add_test(NAME pipeline_medical_slam_euroc_network
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh --needs-data $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/medical_slam_euroc.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/medical_slam_euroc_network
      segment.items>=40 slam.tracked_fraction_all>=0.8 slam.rejected.semantic>=1 ate.ate_rmse_m<=0.002
      slam.filter_degraded_frames
      -- --set network=${CMAKE_SOURCE_DIR}/plugins/segmentation/models/endoscapes_unet.onnx
      --set filters=semantic,epipolar)
  set_tests_properties(pipeline_medical_slam_euroc pipeline_medical_slam_euroc_monocular_recording
                       pipeline_medical_slam_euroc_network PROPERTIES SKIP_RETURN_CODE 77)
  set_tests_properties(pipeline_medical_slam_synthetic pipeline_medical_slam_euroc PROPERTIES TIMEOUT 600)
endif()
