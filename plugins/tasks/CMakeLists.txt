# The surgical task layer (issue 9): procedures (HFSM files), the supervisor,
# the dispatcher, observers, the simulated RCM arm and the closed loop. A plain
# library, tested without the framework, plus stage adapters.
add_library(mspipe_tasks_lib OBJECT
  observer_events.cpp
  procedure.cpp
  supervisor.cpp
  dispatcher.cpp
  observers.cpp
  rcm_arm.cpp
  collision.cpp
  robot_sim.cpp
  task_loop.cpp
  targets.cpp
  script.cpp
  object_adapter.cpp
  displacement.cpp
  object_error.cpp
  registration_checks.cpp
  scene_plot.cpp)
target_link_libraries(mspipe_tasks_lib PUBLIC mspipe_core yaml-cpp opencv_imgproc)
target_include_directories(mspipe_tasks_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(mspipe_tasks_lib PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_tasks_lib PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                                                  POSITION_INDEPENDENT_CODE ON)

mspipe_add_plugin(tasks
  SOURCES plugin.cpp
          stage_params.cpp
          report.cpp
          supervisor_stage.cpp
          closed_loop_stage.cpp
          robot_sim_stage.cpp
          observer_stages.cpp
          targets_stage.cpp
          script_stage.cpp
          displacement_stage.cpp
          object_error_stage.cpp
          scene_plot_stage.cpp
          $<TARGET_OBJECTS:mspipe_tasks_lib>
  LIBRARIES yaml-cpp opencv_imgproc opencv_imgcodecs ${PCL_COMMON_LIBRARIES})
target_include_directories(mspipe_tasks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The observers read PointCloud payloads (PCL headers).
target_include_directories(mspipe_tasks SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

if(MSPIPE_BUILD_TESTS)
  add_executable(mspipe_tasks_tests
    tests/test_procedure.cpp
    tests/test_supervisor.cpp
    tests/test_machines.cpp
    tests/test_observers.cpp
    tests/test_robot_sim.cpp
    tests/test_collision.cpp
    tests/test_task_loop.cpp
    tests/test_targets.cpp
    tests/test_displacement.cpp
    tests/test_registration_checks.cpp
    tests/test_scene_plot.cpp
    $<TARGET_OBJECTS:mspipe_tasks_lib>)
  # The synthetic scene's plain geometry is the ground truth of the apex and collision tests.
  target_link_libraries(mspipe_tasks_tests PRIVATE mspipe_tasks_lib mspipe::synthetic_scene GTest::gtest_main)
  target_compile_options(mspipe_tasks_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_tasks_tests PRIVATE MSPIPE_PROCEDURES="${CMAKE_SOURCE_DIR}/procedures")
  gtest_discover_tests(mspipe_tasks_tests DISCOVERY_TIMEOUT 60)

  # Perception -> triggers on the rendered catheter scene: the synthetic scene, the template tracker, the task loop.
  add_executable(mspipe_catheter_scene_tests
    tests/test_catheter_scene.cpp
    $<TARGET_OBJECTS:mspipe_tasks_lib>
    $<TARGET_OBJECTS:mspipe_segmentation_lib>)
  target_include_directories(mspipe_catheter_scene_tests PRIVATE ${CMAKE_SOURCE_DIR}/plugins/segmentation)
  target_link_libraries(mspipe_catheter_scene_tests PRIVATE mspipe_tasks_lib mspipe_segmentation_lib
                        mspipe::synthetic_scene GTest::gtest_main)
  target_compile_options(mspipe_catheter_scene_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_catheter_scene_tests PRIVATE MSPIPE_PROCEDURES="${CMAKE_SOURCE_DIR}/procedures")
  gtest_discover_tests(mspipe_catheter_scene_tests DISCOVERY_TIMEOUT 60)

  add_test(NAME pipeline_bladder_pushing_scripted
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/bladder_pushing_scripted.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/bladder_pushing_scripted
      task.outcome task.duration_s task.transitions task.final_target_error_mm task.time_to_target_s)
  # The open-loop stages in one pipeline: script, observers, merger, supervisor, robot.sim.
  add_test(NAME pipeline_tasks_catheter_open_loop
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_CURRENT_SOURCE_DIR}/tests/pipelines/catheter_open_loop.yaml
      ${CMAKE_BINARY_DIR}/pipeline_runs/tasks_catheter_open_loop
      supervisor.outcome supervisor.time_to_target_s arm.steps arm.refusals)
  # The end-to-end demo as the README runs it: 150 frames (5 s) of map, then the task (~25 s wall).
  add_test(NAME pipeline_bladder_pushing_synthetic
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/bladder_pushing_synthetic.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/bladder_pushing_synthetic
      targets.bladder_apex_error_mm accuracy.tre_rmse_mm task.outcome task.duration_s task.time_to_target_s
      task.final_target_error_mm registered.coverage registered.agreement_mm registered.passed plot.path_points)
  # A wrong registration must be refused and the arm must stay at its safe position (outcome incomplete).
  # Until the epipolar filter's homography search was capped, label-blind seed 2 with instruments mis-registered by itself (TRE 144 mm,
  # fitness 0.856); such natural failures come and go with every SLAM change, so the wrong registration is
  # now made on purpose: ICP starts from the model turned 90 degrees at the origin
  # (tests/pipelines/data/wrong_start_yaw90.txt) instead of the global search's result.
  add_test(NAME pipeline_bladder_pushing_refuses_wrong_registration
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/bladder_pushing_synthetic.yaml
      ${CMAKE_BINARY_DIR}/pipeline_runs/bladder_pushing_refuses_wrong_registration
      registered.failed_check task.outcome
      -- --set seed=2 --set instruments=2 --set filters=[epipolar] --set expect_outcome=incomplete
         --set use_labels=false --set global_init_file=${CMAKE_SOURCE_DIR}/tests/pipelines/data/wrong_start_yaw90.txt)
  # The catheter grasp on the synthetic scene (11 s of frames, ~11 s wall); gated on success and the grasp error.
  # A SLAM that never initialises (4 frames) leaves an empty map: the registrations report "nothing to register"
  # (not converged, fitness 0) instead of stopping the run, the observer refuses it and the arm stays at its safe
  # position (outcome incomplete, which this run expects: exit 0).
  add_test(NAME pipeline_bladder_pushing_without_a_map
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/expect_exit.sh 0 $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/bladder_pushing_synthetic.yaml
      ${CMAKE_BINARY_DIR}/pipeline_runs/bladder_pushing_without_a_map
      slam.initializations=0 coarse.converged=0 fine.converged=0 registered.fitness=0 task.outcome=incomplete
      -- --set frames=4 --set expect_outcome=incomplete)
  add_test(NAME pipeline_catheter_grasp_synthetic
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/catheter_grasp_synthetic.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/catheter_grasp_synthetic
      task.outcome task.duration_s task.grasp_error_mm task.grasp_tracking_error_mm tracking.pixel_error_median)
  # Its reset path: the surgeon's tool hides the catheter while the arm follows it (r1), then the task resumes.
  add_test(NAME pipeline_catheter_grasp_synthetic_occluded
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/catheter_grasp_synthetic.yaml
      ${CMAKE_BINARY_DIR}/pipeline_runs/catheter_grasp_synthetic_occluded
      task.outcome task.resets task.grasp_error_mm -- --set occlude_s=1.0)
  set_tests_properties(pipeline_bladder_pushing_scripted pipeline_tasks_catheter_open_loop
                       pipeline_bladder_pushing_synthetic pipeline_bladder_pushing_refuses_wrong_registration
                       pipeline_catheter_grasp_synthetic pipeline_catheter_grasp_synthetic_occluded
                       PROPERTIES TIMEOUT 300)
endif()
