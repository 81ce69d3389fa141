# SLAM stages (slam.orb and its tools). The plain library (no framework types
# beyond payloads) is built once as mspipe_slam_lib and linked by the plugin
# and the tests. Its folders are its parts (docs/slam.md, "Code"):
#   features/           ORB extraction, bag-of-words vocabulary, stereo matching
#   geometry/           two-view and multi-motion initialisation, triangulation, PnP, Sim(3), BA, pose graphs
#   tracking/           frames, the map, guided matching, pose optimisation, tracking, local mapping, the kinematic scale
#   place_recognition/  keyframe database, relocalisation, loop closing
#   dynamic/            dynamic-feature filters (interface: include/mspipe/slam/feature_filter.hpp)
#   breathing/          the breathing-motion model and its use in tracking and mapping
#   map_files/          .msmap map files and the exported map and records
#   (top)               SlamSystem, slam.orb's parameters and stage, the plugin
# Each .cmake below appends to SLAM_LIBRARY_SOURCES, SLAM_STAGE_SOURCES and
# SLAM_TEST_SOURCES (paths relative to this folder) and adds its tests; all
# are required.

# The SLAM's public interface for other plugins: the dynamic-feature filter
# header (header-only), installed beside the core's headers.
add_library(mspipe_slam_filter_interface INTERFACE)
target_include_directories(mspipe_slam_filter_interface INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mspipe_slam_filter_interface INTERFACE mspipe_core)
install(DIRECTORY include/mspipe DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(SLAM_LIBRARY_SOURCES)
set(SLAM_STAGE_SOURCES)
set(SLAM_TEST_SOURCES)
include(${CMAKE_CURRENT_SOURCE_DIR}/features.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/geometry.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/system.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/dynamic.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/place_recognition.cmake)

find_package(Ceres REQUIRED)
set(SLAM_LIBRARIES opencv_features2d opencv_calib3d opencv_imgproc opencv_imgcodecs opencv_video Ceres::ceres)

add_library(mspipe_slam_lib STATIC ${SLAM_LIBRARY_SOURCES})
target_include_directories(mspipe_slam_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mspipe_slam_lib PUBLIC mspipe_core mspipe_slam_filter_interface ${SLAM_LIBRARIES})
target_compile_options(mspipe_slam_lib PRIVATE ${MSPIPE_WARNINGS})
set_target_properties(mspipe_slam_lib PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

mspipe_add_plugin(slam SOURCES plugin.cpp ${SLAM_STAGE_SOURCES} LIBRARIES mspipe_slam_lib)

if(MSPIPE_BUILD_TESTS)
  add_executable(mspipe_slam_tests ${SLAM_TEST_SOURCES})
  target_link_libraries(mspipe_slam_tests PRIVATE mspipe_slam_lib GTest::gtest_main mspipe_test_support)
  target_compile_options(mspipe_slam_tests PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_slam_tests PRIVATE MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
    MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(mspipe_slam_tests DISCOVERY_TIMEOUT 60)
endif()
