# The SLAM system (issue 5): frames, the map, the matcher, tracking, local
# mapping, the kinematic scale and the slam.orb stage. Included by CMakeLists.txt.
list(APPEND SLAM_LIBRARY_SOURCES
  tracking/slam_frame.cpp
  features/stereo_matching.cpp
  tracking/map.cpp
  breathing/point_motion.cpp
  breathing/breathing_compensation.cpp
  tracking/orb_matcher.cpp
  tracking/frame_pose.cpp
  tracking/kinematic_scale.cpp
  tracking/local_mapping.cpp
  tracking/tracking.cpp
  slam_system.cpp
  map_files/map_export.cpp)
list(APPEND SLAM_STAGE_SOURCES
  orb_slam_stage.cpp
  orb_slam_params.cpp
  vocabulary_location.cpp)
list(APPEND SLAM_TEST_SOURCES
  tests/test_feature_grid.cpp
  tests/test_stereo_matching.cpp
  tests/test_map.cpp
  tests/test_breathing_compensation.cpp
  tests/test_orb_matcher.cpp
  tests/test_kinematic_scale.cpp
  tests/test_slam_synthetic.cpp
  tests/test_slam_real_data.cpp
  tests/test_slam_soak.cpp)

# The committed vocabulary sits next to the plugin's install folder
# (<prefix>/share/mspipe/slam/), and in the same place relative to the plugin
# in the build tree, so slam.orb finds it from its own location either way.
set(MSPIPE_SLAM_VOCABULARY ${CMAKE_CURRENT_SOURCE_DIR}/vocabulary/orb_k10_l4.msvoc)
set(MSPIPE_SLAM_DATA_SUBDIR ${CMAKE_INSTALL_DATADIR}/mspipe/slam)
install(FILES ${MSPIPE_SLAM_VOCABULARY} DESTINATION ${MSPIPE_SLAM_DATA_SUBDIR} OPTIONAL)

# Runs once the plugin and test targets exist (end of this folder).
function(mspipe_slam_system_targets)
  if(TARGET mspipe_slam)
    # The map output is a PointCloud payload (PCL types).
    target_include_directories(mspipe_slam SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(mspipe_slam PRIVATE ${PCL_COMMON_LIBRARIES})
    target_compile_definitions(mspipe_slam PRIVATE
      MSPIPE_SLAM_VOCABULARY_NAME="orb_k10_l4.msvoc"
      MSPIPE_SLAM_DATA_FROM_PLUGIN="../../../${MSPIPE_SLAM_DATA_SUBDIR}"
      MSPIPE_SLAM_SOURCE_VOCABULARY="${MSPIPE_SLAM_VOCABULARY}")
    if(EXISTS ${MSPIPE_SLAM_VOCABULARY})
      add_custom_command(TARGET mspipe_slam POST_BUILD
        COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/${MSPIPE_SLAM_DATA_SUBDIR}
        COMMAND ${CMAKE_COMMAND} -E copy_if_different ${MSPIPE_SLAM_VOCABULARY}
                ${CMAKE_BINARY_DIR}/${MSPIPE_SLAM_DATA_SUBDIR}/
        COMMENT "Copying the SLAM vocabulary next to the build's plugins")
    endif()
  endif()
  if(TARGET mspipe_slam_tests)
    # The real-data tests read EuRoC through the sensors' reader and rectifier.
    target_link_libraries(mspipe_slam_tests PRIVATE mspipe_sensors_lib)
  endif()
endfunction()
cmake_language(DEFER CALL mspipe_slam_system_targets)

if(MSPIPE_BUILD_TESTS)
  set(_slam_run ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh)
  # Value gates (issue 23), each about 2x the error / 0.7-0.8x the fraction measured on 2026-12-24
  # (build/bin/mspipe run pipelines/P.yaml): a SLAM that is lost, frozen or far off fails them.
  # A frozen estimate's ATE on these scenes is about 10.5-10.9 mm (the RMS of each run's aligned.tum
  # about its mean; paths 55-60 mm), 30-200x the bounds.
  #   synthetic_slam (monocular, kinematic scale): ATE 0.180 mm, tracked_fraction_all 0.94
  #   synthetic_slam_stereo: ATE 0.189 mm, tracked 1.0;  synthetic_slam_rgbd: ATE 0.052 mm, tracked 1.0
  set(_slam_gates_synthetic_slam ate.ate_rmse_m<=0.00036 slam.tracked_fraction_all>=0.7)
  set(_slam_gates_synthetic_slam_stereo ate.ate_rmse_m<=0.00038 slam.tracked_fraction_all>=0.8)
  set(_slam_gates_synthetic_slam_rgbd ate.ate_rmse_m<=0.0001 slam.tracked_fraction_all>=0.8)
  foreach(p synthetic_slam synthetic_slam_stereo synthetic_slam_rgbd)
    add_test(NAME pipeline_${p}
      COMMAND bash ${_slam_run} $<TARGET_FILE:mspipe> ${CMAKE_SOURCE_DIR}/pipelines/${p}.yaml
        ${CMAKE_BINARY_DIR}/pipeline_runs/${p} ate.ate_rmse_m ate.tracked_fraction slam.time_ms_median
        slam.tracked_fraction slam.keyframes slam.map_points slam.scale ${_slam_gates_${p}})
  endforeach()
  # The bundled micro sequence stands still (ground truth: 6.4 mm of path, all of it jitter), so the
  # estimate that never moves scores an ATE of 0.66 mm against it: the ATE gate catches a SLAM that
  # wanders off, not one that freezes; the map's size catches one that stops seeing the scene.
  # Measured: ATE 0.772 mm (se3), tracked_fraction_all 1.0, 419 map points.
  add_test(NAME pipeline_euroc_stereo
    COMMAND bash ${_slam_run} --needs-data $<TARGET_FILE:mspipe> ${CMAKE_SOURCE_DIR}/pipelines/euroc_stereo.yaml
      ${CMAKE_BINARY_DIR}/pipeline_runs/euroc_stereo ate.ate_rmse_m ate.tracked_fraction slam.time_ms_median
      slam.tracked_fraction ate.ate_rmse_m<=0.0015 slam.tracked_fraction_all>=0.8 slam.map_points>=290)
  # Run, not only validated. The bundled sequence stands still: a monocular map cannot start on it
  # (measured: 0 initialisations, tracked fraction 0, no ATE), so what is gated is that the run
  # completes with every frame reaching the SLAM and reports its tracked fraction. Give a moving
  # sequence with --set dataset=... to score it.
  add_test(NAME pipeline_euroc_mono
    COMMAND bash ${_slam_run} --needs-data $<TARGET_FILE:mspipe> ${CMAKE_SOURCE_DIR}/pipelines/euroc_mono.yaml
      ${CMAKE_BINARY_DIR}/pipeline_runs/euroc_mono euroc.items>=40 slam.frames>=40 slam.tracked_fraction
      ate.tracked_fraction)
  # No TUM sequence is bundled: slambook's real RGB-D frames in the TUM layout stand in.
  add_test(NAME pipeline_tum_rgbd
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/tum_view_of_slambook.sh $<TARGET_FILE:mspipe> ${CMAKE_SOURCE_DIR}
      ${CMAKE_BINARY_DIR}/pipeline_runs/tum_rgbd)
  set_tests_properties(pipeline_euroc_stereo pipeline_euroc_mono pipeline_tum_rgbd PROPERTIES SKIP_RETURN_CODE 77)
  set_tests_properties(pipeline_synthetic_slam pipeline_synthetic_slam_stereo pipeline_synthetic_slam_rgbd
    pipeline_euroc_stereo pipeline_tum_rgbd PROPERTIES TIMEOUT 600)
endif()
