add_executable(mspipe_bench_overhead overhead.cpp)
target_link_libraries(mspipe_bench_overhead PRIVATE mspipe_core)
target_compile_options(mspipe_bench_overhead PRIVATE ${MSPIPE_WARNINGS})

add_executable(mspipe_bench_sensors sensors_fps.cpp $<TARGET_OBJECTS:mspipe_sensors_lib>)
target_link_libraries(mspipe_bench_sensors PRIVATE mspipe_sensors_lib mspipe::synthetic_scene)
target_compile_definitions(mspipe_bench_sensors PRIVATE MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

if(TARGET mspipe_slam_lib)
  add_executable(mspipe_bench_slam_geometry slam_geometry.cpp)
  target_link_libraries(mspipe_bench_slam_geometry PRIVATE mspipe_slam_lib)
  target_include_directories(mspipe_bench_slam_geometry PRIVATE ${CMAKE_SOURCE_DIR}/plugins/slam/tests)
  target_compile_options(mspipe_bench_slam_geometry PRIVATE ${MSPIPE_WARNINGS})
endif()

# ORB extraction and vocabulary timings of the SLAM's feature library (docs/performance.md).
if(TARGET mspipe_slam_lib)
  add_executable(mspipe_bench_orb orb_extraction.cpp)
  target_link_libraries(mspipe_bench_orb PRIVATE mspipe_slam_lib mspipe::synthetic_scene)
  target_compile_options(mspipe_bench_orb PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_bench_orb PRIVATE MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    MSPIPE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
endif()

# Tracking time per frame of the whole SLAM on the synthetic scene (docs/performance.md, docs/slam.md).
if(TARGET mspipe_slam_lib)
  add_executable(mspipe_bench_slam slam_tracking.cpp)
  target_link_libraries(mspipe_bench_slam PRIVATE mspipe_slam_lib mspipe::synthetic_scene)
  target_include_directories(mspipe_bench_slam PRIVATE ${CMAKE_SOURCE_DIR}/plugins/slam/tests)
  target_compile_options(mspipe_bench_slam PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_bench_slam PRIVATE MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

# Registration steps at 10k / 50k / 100k points against PCL's ICP (docs/performance.md).
add_executable(mspipe_bench_registration registration_steps.cpp $<TARGET_OBJECTS:mspipe_registration_lib>)
target_link_libraries(mspipe_bench_registration PRIVATE mspipe_registration_lib)
target_include_directories(mspipe_bench_registration PRIVATE ${CMAKE_SOURCE_DIR}/plugins/registration/tests)
target_compile_options(mspipe_bench_registration PRIVATE ${MSPIPE_WARNINGS} -Wno-array-bounds)

# Dynamic-feature filters and the breathing model: time per frame at ~1000 features (plugins/slam/dynamic).
if(TARGET mspipe_slam_dynamic)
  find_package(Ceres REQUIRED)  # its imported target is local to each directory
  add_executable(mspipe_bench_filters dynamic_filters.cpp
    ${CMAKE_SOURCE_DIR}/plugins/slam/dynamic/tests/synthetic_filter_input.cpp
    $<TARGET_OBJECTS:mspipe_slam_dynamic>)
  target_include_directories(mspipe_bench_filters PRIVATE ${CMAKE_SOURCE_DIR}/plugins/slam
    ${CMAKE_SOURCE_DIR}/plugins/slam/dynamic/tests)
  target_link_libraries(mspipe_bench_filters PRIVATE mspipe_core mspipe_slam_filter_interface mspipe::synthetic_scene opencv_features2d
    opencv_calib3d opencv_video opencv_imgproc opencv_imgcodecs Ceres::ceres)
  target_compile_options(mspipe_bench_filters PRIVATE ${MSPIPE_WARNINGS})
endif()

# Pipeline validation time against the number of nodes (issue 24: it was quadratic).
add_executable(mspipe_bench_pipeline_validation pipeline_validation.cpp)
target_link_libraries(mspipe_bench_pipeline_validation PRIVATE mspipe_core)
target_compile_options(mspipe_bench_pipeline_validation PRIVATE ${MSPIPE_WARNINGS})

# Soak: memory, time per frame and map size over 10,000 frames of a path that revisits (docs/reliability.md).
if(TARGET mspipe_slam_lib)
  add_executable(mspipe_bench_slam_soak slam_soak.cpp)
  target_link_libraries(mspipe_bench_slam_soak PRIVATE mspipe_slam_lib mspipe::synthetic_scene)
  target_include_directories(mspipe_bench_slam_soak PRIVATE ${CMAKE_SOURCE_DIR}/plugins/slam/tests)
  target_compile_options(mspipe_bench_slam_soak PRIVATE ${MSPIPE_WARNINGS})
  target_compile_definitions(mspipe_bench_slam_soak PRIVATE MSPIPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
