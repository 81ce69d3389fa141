add_executable(mspipe_bench_overhead overhead.cpp)
target_link_libraries(mspipe_bench_overhead PRIVATE mspipe_core)
target_compile_options(mspipe_bench_overhead PRIVATE ${MSPIPE_WARNINGS})

add_executable(mspipe_bench_sensors sensors_fps.cpp $<TARGET_OBJECTS:mspipe_sensors_lib>
  $<TARGET_OBJECTS:mspipe_sensors_synthetic>)
target_link_libraries(mspipe_bench_sensors PRIVATE mspipe_sensors_lib ${PCL_COMMON_LIBRARIES})
target_include_directories(mspipe_bench_sensors PRIVATE ${CMAKE_SOURCE_DIR}/plugins/sensors/synthetic)
target_compile_definitions(mspipe_bench_sensors PRIVATE MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
