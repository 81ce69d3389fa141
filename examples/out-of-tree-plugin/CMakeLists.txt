# A third-party stage plugin built against an installed mspipe:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/mspipe/is/installed -DCMAKE_BUILD_TYPE=Release && cmake --build build
#   MSPIPE_PLUGIN_PATH=$PWD/build/plugins mspipe run scale.yaml
#   MSPIPE_PLUGIN_PATH=$PWD/build/plugins mspipe validate specular_slam.yaml   # the feature filter
cmake_minimum_required(VERSION 3.20)
project(mspipe_example_plugin CXX)

find_package(mspipe 0.1 REQUIRED)

mspipe_add_plugin(example
  SOURCES scale_stage.cpp specular_filter.cpp
  OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/plugins)
