# A third-party stage plugin built against an installed mspipe:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/mspipe/is/installed -DCMAKE_BUILD_TYPE=Release && cmake --build build
#   MSPIPE_PLUGIN_PATH=$PWD/build/plugins mspipe run scale.yaml
#   MSPIPE_PLUGIN_PATH=$PWD/build/plugins mspipe validate specular_slam.yaml   # the feature filter
#   ctest --test-dir build                                                    # its tests (needs GoogleTest)
cmake_minimum_required(VERSION 3.20)
project(mspipe_example_plugin CXX)

find_package(mspipe 0.1 REQUIRED)

mspipe_add_plugin(example
  SOURCES scale_stage.cpp specular_filter.cpp
  OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/plugins)

# Its tests, with mspipe's stage harness (mspipe::testing).
include(CTest)
find_package(GTest)
if(BUILD_TESTING AND GTest_FOUND)
  add_executable(example_tests test_example.cpp)
  target_link_libraries(example_tests PRIVATE mspipe::testing GTest::gtest_main)
  target_compile_definitions(example_tests PRIVATE EXAMPLE_PLUGIN_FILE="$<TARGET_FILE:mspipe_example>")
  add_dependencies(example_tests mspipe_example)
  include(GoogleTest)
  gtest_discover_tests(example_tests)
endif()
