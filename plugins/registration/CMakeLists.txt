# Registration of a pre-operative model onto the intra-operative reconstruction
# (issue 6). A plain library (IO, preprocessing, global registration, ICP,
# metrics, visibility), tested without the framework, plus stage adapters.
# PCL-heavy templates are kept to three translation units: preprocess.cpp,
# global_registration.cpp and icp.cpp (model_io.cpp holds the VTK readers).
find_package(PCL 1.10 REQUIRED COMPONENTS common io kdtree search filters features keypoints registration
             sample_consensus surface)

# GCC 12 reports -Warray-bounds false positives inside Eigen's Umeyama (system
# header, instantiated by PCL's SVD estimation) at code generation time.
set_source_files_properties(global_registration.cpp icp.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)

# The plain library, compiled once and shared by the plugin and its tests.
add_library(mspipe_registration_lib OBJECT
  model_io.cpp
  preprocess.cpp
  global_registration.cpp
  icp.cpp
  registration_metrics.cpp
  visible_surface.cpp)
target_link_libraries(mspipe_registration_lib PUBLIC mspipe_core ${PCL_LIBRARIES})
target_include_directories(mspipe_registration_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# SYSTEM: PCL 1.13 headers are not -Wpedantic clean.
target_include_directories(mspipe_registration_lib SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_options(mspipe_registration_lib PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_registration_lib PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                                                         POSITION_INDEPENDENT_CODE ON)

mspipe_add_plugin(registration
  SOURCES plugin.cpp model_stages.cpp registration_stages.cpp $<TARGET_OBJECTS:mspipe_registration_lib>
  LIBRARIES ${PCL_LIBRARIES})
target_include_directories(mspipe_registration PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mspipe_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

if(MSPIPE_BUILD_TESTS)
  add_executable(mspipe_registration_tests
    tests/test_model_io.cpp
    tests/test_preprocess.cpp
    tests/test_registration.cpp
    tests/test_visible_surface.cpp
    $<TARGET_OBJECTS:mspipe_registration_lib>)
  target_link_libraries(mspipe_registration_tests PRIVATE mspipe_registration_lib GTest::gtest_main ${PCL_LIBRARIES})
  target_compile_options(mspipe_registration_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_registration_tests PRIVATE MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
  gtest_discover_tests(mspipe_registration_tests DISCOVERY_TIMEOUT 60)
endif()
