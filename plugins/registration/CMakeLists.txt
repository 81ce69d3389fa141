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
endif()
