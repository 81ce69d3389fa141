# Registration of a pre-operative model onto the intra-operative reconstruction
# (issue 6). A plain library (IO, preprocessing, global registration, ICP,
# metrics, visibility), tested without the framework, plus stage adapters.
# PCL-heavy templates are kept to a few translation units: preprocess.cpp
# (filters, normals, MLS), features.cpp (ISS, FPFH, descriptor k-d tree),
# icp.cpp (point k-d tree), poisson_smoothing.cpp (precompiled Poisson) and
# model_io.cpp (PCD/PLY/VTK readers).
find_package(PCL 1.10 REQUIRED COMPONENTS common io kdtree search filters features keypoints registration
             sample_consensus surface)
# ICP spreads its correspondence search over the cores (fixed blocks: same result with any thread count).
find_package(OpenMP COMPONENTS CXX)

# GCC 12 reports -Warray-bounds false positives inside Eigen's Umeyama (system
# header, instantiated by PCL's SVD estimation) at code generation time.
set_source_files_properties(correspondence_ransac.cpp global_registration.cpp icp.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)

# The plain library, compiled once and shared by the plugin and its tests.
add_library(mspipe_registration_lib OBJECT
  model_io.cpp
  model_file_check.cpp
  cloud_checks.cpp
  preprocess.cpp
  correspondence_ransac.cpp
  depth_cloud.cpp
  features.cpp
  label_agreement.cpp
  global_registration.cpp
  icp.cpp
  poisson_smoothing.cpp
  registration_metrics.cpp
  visible_surface.cpp)
target_link_libraries(mspipe_registration_lib PUBLIC mspipe_core ${PCL_LIBRARIES})
if(OpenMP_CXX_FOUND)
  target_link_libraries(mspipe_registration_lib PUBLIC OpenMP::OpenMP_CXX)
endif()
target_include_directories(mspipe_registration_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# SYSTEM: PCL 1.13 headers are not -Wpedantic clean.
target_include_directories(mspipe_registration_lib SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_options(mspipe_registration_lib PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_registration_lib PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                                                         POSITION_INDEPENDENT_CODE ON)

mspipe_add_plugin(registration
  SOURCES plugin.cpp model_stages.cpp registration_stages.cpp $<TARGET_OBJECTS:mspipe_registration_lib>
  LIBRARIES ${PCL_LIBRARIES} $<$<BOOL:${OpenMP_CXX_FOUND}>:OpenMP::OpenMP_CXX>)
target_include_directories(mspipe_registration PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mspipe_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

# The seeded synthetic trials behind docs/registration.md (a tool, not a test: 50 trials take a minute).
add_library(mspipe_registration_trials_lib OBJECT tests/registration_trials.cpp)
target_link_libraries(mspipe_registration_trials_lib PUBLIC mspipe_registration_lib)
target_include_directories(mspipe_registration_trials_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)
target_compile_options(mspipe_registration_trials_lib PRIVATE ${MSPIPE_WARNINGS})
add_executable(mspipe_registration_trials tools/registration_trials.cpp
  $<TARGET_OBJECTS:mspipe_registration_trials_lib> $<TARGET_OBJECTS:mspipe_registration_lib>)
target_link_libraries(mspipe_registration_trials PRIVATE mspipe_registration_trials_lib)
target_compile_options(mspipe_registration_trials PRIVATE ${MSPIPE_WARNINGS})

if(MSPIPE_BUILD_TESTS)
  # The library without the framework.
  add_executable(mspipe_registration_tests
    tests/test_model_io.cpp
    tests/test_model_file_check.cpp
    tests/test_poisson_depth.cpp
    tests/test_preprocess.cpp
    tests/test_label_agreement.cpp
    tests/test_ransac.cpp
    tests/test_registration.cpp
    tests/test_visible_surface.cpp
    $<TARGET_OBJECTS:mspipe_registration_trials_lib>
    $<TARGET_OBJECTS:mspipe_registration_lib>)
  target_link_libraries(mspipe_registration_tests PRIVATE mspipe_registration_trials_lib GTest::gtest_main
                                                          mspipe_test_support)
  target_compile_options(mspipe_registration_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_registration_tests PRIVATE MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
  gtest_discover_tests(mspipe_registration_tests DISCOVERY_TIMEOUT 60)

  # The stages through the framework: the built plugins loaded as `mspipe run` loads them.
  add_executable(mspipe_registration_stage_tests tests/test_stages.cpp $<TARGET_OBJECTS:mspipe_registration_lib>)
  target_link_libraries(mspipe_registration_stage_tests PRIVATE mspipe_registration_lib GTest::gtest_main mspipe_test_support)
  target_include_directories(mspipe_registration_stage_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_compile_options(mspipe_registration_stage_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_registration_stage_tests PRIVATE
    MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
    MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    MSPIPE_PLUGIN_DIR="${MSPIPE_PLUGIN_OUTPUT_DIR}")
  add_dependencies(mspipe_registration_stage_tests mspipe_registration mspipe_sensors)
  gtest_discover_tests(mspipe_registration_stage_tests DISCOVERY_TIMEOUT 60)

  # Issue 24: bad models through `mspipe run register_preop.yaml` end with 65 and say why.
  set(_bad ${CMAKE_SOURCE_DIR}/tests/pipelines/data/reliability)
  set(_data ${CMAKE_SOURCE_DIR}/../shared/data)
  function(mspipe_registration_error_test name pattern)
    add_test(NAME reliability_${name}
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/expect_error.sh 65 "${pattern}" --needs ${_data}/clouds/bun4.pcd
              --not "items were dropped" -- $<TARGET_FILE:mspipe> run ${CMAKE_SOURCE_DIR}/pipelines/register_preop.yaml
              --out ${CMAKE_BINARY_DIR}/pipeline_runs/reliability_${name} --quiet ${ARGN})
    set_tests_properties(reliability_${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  endfunction()
  mspipe_registration_error_test(ply_count_above_data "count_exceeds.ply: element vertex \\(100000 declared\\)"
    --set model=${_bad}/count_exceeds.ply)
  mspipe_registration_error_test(vtk_wrong_polygons "wrong_polygons.vtk:7: POLYGONS"
    --set model=${_bad}/wrong_polygons.vtk)
  mspipe_registration_error_test(pcd_garbage "garbage.pcd:2: not a PCD header line: 'garbage'"
    --set model=${_bad}/garbage.pcd)
  mspipe_registration_error_test(three_points "all 3 points were removed by preprocessing.*nothing left to register"
    --set model=${_bad}/three.ply)
  mspipe_registration_error_test(line_cloud "nothing left to register|one line"
    --set model=${_bad}/line.ply)
  # An intra-operative cloud emptied by preprocessing: not converged (the task layer refuses it), and
  # register_preop.yaml's require_convergence makes that exit 3, not 0 with an untrusted transform.txt.
  add_test(NAME reliability_target_emptied_fails_the_gate
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/expect_error.sh 3 "the target cloud is empty: nothing to register"
            --needs ${_data}/clouds/bun0.pcd -- $<TARGET_FILE:mspipe> run ${CMAKE_SOURCE_DIR}/pipelines/register_preop.yaml
            --out ${CMAKE_BINARY_DIR}/pipeline_runs/reliability_target_emptied --quiet --set target=${_bad}/three.ply)
  set_tests_properties(reliability_target_emptied_fails_the_gate PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  # A liver in mm run with the default unit m: every point lost, the extent and the probable unit named.
  mspipe_registration_error_test(model_unit_mm_as_m "probably in mm.*|nothing left to register.*1000 times too large"
    --set model=${_data}/meshes/preop_liver_multi/liver.vtk --set target=${_data}/meshes/preop_liver_multi/liver.vtk)
endif()
