# libFuzzer harnesses for every reader of outside data (issue 24), one per
# reader, and their regression replay.
#
# With MSPIPE_FUZZ (clang; scripts/fuzz.sh) each harness is a libFuzzer
# executable fuzz_NAME, built from the reader's own sources rather than the
# plugins' libraries, so only what the readers need is compiled (target
# mspipe_fuzz). In the ordinary build each harness is linked with
# replay_main.cpp to the libraries already built, and CTest feeds it every
# seed (fuzz/seeds/NAME) and every crash ever found (fuzz/regressions/NAME).
set(_fuzz ${CMAKE_CURRENT_SOURCE_DIR})
set(_reg ${CMAKE_SOURCE_DIR}/plugins/registration)
set(_sen ${CMAKE_SOURCE_DIR}/plugins/sensors)
set(_slam ${CMAKE_SOURCE_DIR}/plugins/slam)
set(MSPIPE_FUZZ_PLUGIN_DIR "${MSPIPE_PLUGIN_OUTPUT_DIR}" CACHE PATH
    "Plugins whose stage types fuzz_pipeline validates against (the fuzz build uses the ordinary build's)")

if(MSPIPE_FUZZ)
  add_custom_target(mspipe_fuzz)
endif()

# mspipe_fuzz_harness(NAME SOURCE file
#                     [FUZZ_SOURCES reader sources compiled into the fuzzer]
#                     [FUZZ_LIBRARIES what those need]
#                     [LIBRARIES what the replay links instead, from the ordinary build]
#                     [DEFINITIONS ...] [INCLUDES ...])
function(mspipe_fuzz_harness name)
  cmake_parse_arguments(H "" "SOURCE" "FUZZ_SOURCES;FUZZ_LIBRARIES;LIBRARIES;DEFINITIONS;INCLUDES" ${ARGN})
  if(MSPIPE_FUZZ)
    set(target fuzz_${name})
    add_executable(${target} ${_fuzz}/${H_SOURCE} ${H_FUZZ_SOURCES})
    target_link_libraries(${target} PRIVATE mspipe_core ${H_FUZZ_LIBRARIES})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    add_dependencies(mspipe_fuzz ${target})
  elseif(MSPIPE_BUILD_TESTS)
    set(target fuzz_replay_${name})
    add_executable(${target} ${_fuzz}/${H_SOURCE} ${_fuzz}/replay_main.cpp)
    target_link_libraries(${target} PRIVATE mspipe_core ${H_LIBRARIES})
    add_test(NAME fuzz_replay_${name} COMMAND ${target} ${_fuzz}/seeds/${name} ${_fuzz}/regressions/${name})
    set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT 120)
  else()
    return()
  endif()
  target_include_directories(${target} PRIVATE ${_fuzz} ${H_INCLUDES})
  target_compile_definitions(${target} PRIVATE ${H_DEFINITIONS})
  target_compile_options(${target} PRIVATE ${MSPIPE_WARNINGS})
endfunction()

mspipe_fuzz_harness(trajectory SOURCE fuzz_trajectory.cpp)
mspipe_fuzz_harness(calibration SOURCE fuzz_calibration.cpp)
mspipe_fuzz_harness(pipeline SOURCE fuzz_pipeline.cpp
  DEFINITIONS MSPIPE_FUZZ_PLUGIN_DIR="${MSPIPE_FUZZ_PLUGIN_DIR}")

if(MSPIPE_FUZZ)
  # Compiled once for the five model harnesses.
  add_library(mspipe_fuzz_model_readers OBJECT ${_reg}/model_io.cpp ${_reg}/model_file_check.cpp)
  target_link_libraries(mspipe_fuzz_model_readers PUBLIC mspipe_core ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES})
  target_include_directories(mspipe_fuzz_model_readers SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
endif()
foreach(ext ply pcd obj stl vtk)
  mspipe_fuzz_harness(model_${ext} SOURCE fuzz_model.cpp
    FUZZ_LIBRARIES mspipe_fuzz_model_readers
    LIBRARIES mspipe_registration_lib
    DEFINITIONS MSPIPE_FUZZ_MODEL_EXT=".${ext}"
    INCLUDES ${_reg} ${PCL_INCLUDE_DIRS})
endforeach()

mspipe_fuzz_harness(tum_rgbd SOURCE fuzz_tum_rgbd.cpp
  FUZZ_SOURCES ${_sen}/tum_rgbd_dataset.cpp ${_sen}/recording_metadata.cpp
  FUZZ_LIBRARIES opencv_imgcodecs opencv_imgproc
  LIBRARIES mspipe_sensors_lib
  INCLUDES ${_sen})
mspipe_fuzz_harness(euroc SOURCE fuzz_euroc.cpp
  FUZZ_SOURCES ${_sen}/euroc_dataset.cpp
  FUZZ_LIBRARIES opencv_imgcodecs opencv_imgproc
  LIBRARIES mspipe_sensors_lib
  INCLUDES ${_sen})

mspipe_fuzz_harness(bow_vocabulary SOURCE fuzz_bow_vocabulary.cpp
  FUZZ_SOURCES ${_slam}/features/bow_vocabulary.cpp
  LIBRARIES mspipe_slam_lib
  INCLUDES ${_slam} ${_slam}/include)
mspipe_fuzz_harness(map_file SOURCE fuzz_map_file.cpp
  FUZZ_SOURCES ${_slam}/map_files/map_file.cpp ${_slam}/features/bow_vocabulary.cpp ${_slam}/tracking/map.cpp ${_slam}/tracking/slam_frame.cpp
               ${_slam}/place_recognition/keyframe_database.cpp ${_slam}/breathing/point_motion.cpp ${_slam}/geometry/sim3.cpp ${_slam}/features/orb_extractor.cpp
               ${_slam}/features/stereo_matching.cpp
  FUZZ_LIBRARIES opencv_features2d opencv_calib3d opencv_imgproc
  LIBRARIES mspipe_slam_lib
  DEFINITIONS MSPIPE_FUZZ_VOCABULARY="${_slam}/vocabulary/orb_k10_l4.msvoc"
  INCLUDES ${_slam} ${_slam}/include)
