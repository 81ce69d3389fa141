# Place recognition on top of the SLAM system (issue 5): relocalisation, loop
# closing (Sim(3) matching and refinement, loop correction, essential graph,
# global BA) and map files. Included by CMakeLists.txt.
list(APPEND SLAM_LIBRARY_SOURCES
  place_recognition/place_recognition.cpp
  place_recognition/relocalizer.cpp
  place_recognition/sim3_matching.cpp
  place_recognition/sim3_refinement.cpp
  place_recognition/loop_closer.cpp
  place_recognition/global_bundle_adjustment.cpp
  map_files/map_file.cpp)
list(APPEND SLAM_TEST_SOURCES
  tests/path_scene.cpp
  tests/test_relocalizer.cpp
  tests/test_sim3_refinement.cpp
  tests/test_loop_closer.cpp
  tests/test_global_bundle_adjustment.cpp
  tests/test_map_file.cpp
  tests/test_place_recognition_system.cpp)
