# Test stages, compiled in-process (unit tests) and as plugins (CLI tests).
add_library(mspipe_test_stages OBJECT stages/test_stages.cpp)
target_link_libraries(mspipe_test_stages PUBLIC mspipe_core)

set(MSPIPE_TEST_PLUGIN_ROOT ${CMAKE_BINARY_DIR}/test_plugins)
mspipe_add_plugin(testing SOURCES stages/test_stages.cpp stages/testing_plugin.cpp
  OUTPUT_DIRECTORY ${MSPIPE_TEST_PLUGIN_ROOT}/testing NO_INSTALL)
# A plugin built for another ABI version, which the core must refuse.
mspipe_add_plugin(abi_probe SOURCES stages/abi_probe.cpp
  OUTPUT_DIRECTORY ${MSPIPE_TEST_PLUGIN_ROOT}/abi_mismatch NO_INSTALL)
target_compile_definitions(mspipe_abi_probe PRIVATE MSPIPE_ABI_VERSION=999)
# A plugin offering a stage type that the util plugin offers too.
mspipe_add_plugin(duplicate SOURCES stages/duplicate_type.cpp
  OUTPUT_DIRECTORY ${MSPIPE_TEST_PLUGIN_ROOT}/duplicate NO_INSTALL)

add_executable(mspipe_cli_tests cli/test_cli.cpp)
target_link_libraries(mspipe_cli_tests PRIVATE mspipe_core GTest::gtest_main mspipe_test_support)
target_compile_options(mspipe_cli_tests PRIVATE ${MSPIPE_WARNINGS})
target_compile_definitions(mspipe_cli_tests PRIVATE
  MSPIPE_BIN="$<TARGET_FILE:mspipe>"
  MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  MSPIPE_TEST_PLUGIN_ROOT="${MSPIPE_TEST_PLUGIN_ROOT}")
add_dependencies(mspipe_cli_tests mspipe mspipe_util mspipe_testing mspipe_abi_probe mspipe_duplicate)
gtest_discover_tests(mspipe_cli_tests DISCOVERY_TIMEOUT 30)

# The core's registry loading the test plugin in-process.
add_executable(mspipe_plugin_lifetime_tests registry/test_plugin_lifetime.cpp)
target_link_libraries(mspipe_plugin_lifetime_tests PRIVATE mspipe_core GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_options(mspipe_plugin_lifetime_tests PRIVATE ${MSPIPE_WARNINGS})
target_compile_definitions(mspipe_plugin_lifetime_tests PRIVATE MSPIPE_TEST_PLUGIN_ROOT="${MSPIPE_TEST_PLUGIN_ROOT}")
add_dependencies(mspipe_plugin_lifetime_tests mspipe_testing)
gtest_discover_tests(mspipe_plugin_lifetime_tests DISCOVERY_TIMEOUT 30)

# A third-party plugin built against the installed package (docs/writing-a-stage.md).
add_test(NAME out_of_tree_plugin
  COMMAND ${CMAKE_COMMAND} -E env CMAKE_GENERATOR=Ninja
          bash ${CMAKE_SOURCE_DIR}/tests/out_of_tree/run.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(out_of_tree_plugin PROPERTIES TIMEOUT 600)

# Canned pipelines, end to end (they skip without ../shared/data).
function(mspipe_pipeline_test name pipeline)
  add_test(NAME pipeline_${name}
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh --needs-data $<TARGET_FILE:mspipe>
            ${CMAKE_SOURCE_DIR}/pipelines/${pipeline} ${CMAKE_BINARY_DIR}/pipeline_runs/${name} ${ARGN})
  set_tests_properties(pipeline_${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endfunction()
mspipe_pipeline_test(eval_trajectory eval_trajectory.yaml ate.ate_rmse_m ate.rpe_trans_rmse_m)
mspipe_pipeline_test(eval_trajectory_sim3 eval_trajectory.yaml ate.scale --
  --set estimate=${CMAKE_SOURCE_DIR}/../shared/data/trajectories/fr2_desk_ORB_kf_mono.txt
  --set groundtruth=${CMAKE_SOURCE_DIR}/../shared/data/trajectories/fr2_desk_groundtruth.txt
  --set alignment=sim3)
mspipe_pipeline_test(euroc_replay euroc_replay.yaml record.frames euroc.items)
# The built-in synthetic scene needs no data.
add_test(NAME pipeline_demo
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe> ${CMAKE_SOURCE_DIR}/pipelines/demo.yaml
          ${CMAKE_BINARY_DIR}/pipeline_runs/demo fusion.points kinematics_error.ate_rmse_m record.frames -- --set frames=30)
add_test(NAME pipeline_synthetic_record
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
          ${CMAKE_SOURCE_DIR}/pipelines/synthetic_record.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/synthetic_record
          record.frames -- --set frames=10)
# The realistic default of the scene (issue 21): the texture source is recorded, the instruments are in view.
add_test(NAME pipeline_synthetic_realistic
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
          ${CMAKE_SOURCE_DIR}/pipelines/synthetic_realistic.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/synthetic_realistic
          scene.tissue_texture scene.instrument_fraction_mean>=0.03 kinematics_error.ate_rmse_m>=0.001 record.frames
          -- --set frames=20)
add_test(NAME pipeline_signal_statistics
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
          ${CMAKE_SOURCE_DIR}/pipelines/signal_statistics.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/signal_statistics
          stats.mean stats.std record.rows)
mspipe_pipeline_test(calib_aruco_markers calib_aruco_markers.yaml markers.markers_found markers.reprojection_px)
# Measured 2026-12-24: fine fitness 0.932, inlier RMSE 4.06 mm (bun0 onto bun4, no initial guess).
mspipe_pipeline_test(register_preop register_preop.yaml coarse.fitness fine.fitness fine.fitness>=0.7
  fine.inlier_rmse_mm<=8)

# Sweeps on Snakemake (workflows/, docs/sweeps.md): the CI sweep end to end, re-runs and a bad sweep file.
add_test(NAME workflow_sweep_ci_small
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/workflows/sweep_ci.sh $<TARGET_FILE:mspipe> ${CMAKE_SOURCE_DIR}
          ${CMAKE_BINARY_DIR}/workflow_runs/sweep_ci)
set_tests_properties(workflow_sweep_ci_small PROPERTIES TIMEOUT 600)
add_test(NAME workflow_sweep_file COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/workflows/test_sweep_file.py)
# The view lost and back (issue 25, pipelines/interruption_synthetic.yaml on the ideal scene, 8 s, lost
# 3-4.5 s): relocalised at the view's return (measured: frame 0 of the return, every later frame posed,
# ATE 0.19 / 0.16 mm against 0.15 mm uninterrupted; docs/slam.md, "Interruptions of the view").
foreach(kind blackout withdrawal)
  add_test(NAME pipeline_interruption_${kind}
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
            ${CMAKE_SOURCE_DIR}/pipelines/interruption_synthetic.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/interruption_${kind}
            ate.posed_after_return>=0.95 ate.frames_to_pose_after_return<=5 ate.frames_to_pose_after_return>=0
            ate.ate_rmse_m<=0.0003 scene.interruption slam.relocalizations>=1
            -- --set realism=ideal --set frames=240 --set interruption=${kind} --set interruption_start_s=3
            --set interruption_end_s=4.5)
  set_tests_properties(pipeline_interruption_${kind} PROPERTIES TIMEOUT 300)
endforeach()
