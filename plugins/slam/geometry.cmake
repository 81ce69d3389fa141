# Geometry and optimisation of the SLAM (issue 5): two-view initialisation,
# triangulation, PnP, Sim(3) and the Ceres back end (pose optimisation, bundle
# adjustment, pose graphs). Included by CMakeLists.txt.
list(APPEND SLAM_LIBRARY_SOURCES
  geometry/two_view_initializer.cpp
  geometry/multi_motion_initializer.cpp
  geometry/triangulation.cpp
  geometry/pnp_solver.cpp
  geometry/sim3.cpp
  geometry/bundle_adjustment.cpp
  geometry/pose_graph.cpp)
list(APPEND SLAM_TEST_SOURCES
  tests/test_two_view_initializer.cpp
  tests/test_multi_motion_initializer.cpp
  tests/test_triangulation.cpp
  tests/test_pnp_solver.cpp
  tests/test_sim3.cpp
  tests/test_bundle_adjustment.cpp
  tests/test_pose_graph.cpp)
