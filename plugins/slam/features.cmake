# Features and place recognition of the SLAM (issue 5): the ORB extractor, the
# bag-of-words vocabulary, the keyframe database and the slam.train_vocabulary
# stage. Included by CMakeLists.txt.
list(APPEND SLAM_LIBRARY_SOURCES
  features/orb_extractor.cpp
  features/bow_vocabulary.cpp
  place_recognition/keyframe_database.cpp)
list(APPEND SLAM_STAGE_SOURCES
  train_vocabulary_stage.cpp)
list(APPEND SLAM_TEST_SOURCES
  tests/test_orb_extractor.cpp
  tests/test_bow_vocabulary.cpp
  tests/test_keyframe_database.cpp)

# The extractor tests render frames with the synthetic scene: once
# mspipe_slam_tests exists (end of this folder), link it the scene's library.
function(mspipe_slam_tests_use_synthetic_scene)
  if(NOT TARGET mspipe_slam_tests)
    return()
  endif()
  target_link_libraries(mspipe_slam_tests PRIVATE mspipe::synthetic_scene)
endfunction()
cmake_language(DEFER CALL mspipe_slam_tests_use_synthetic_scene)

if(MSPIPE_BUILD_TESTS)
  # The canned training pipeline on its default folder (../shared/data/images).
  add_test(NAME pipeline_train_vocabulary
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/pipelines/run.sh --needs-data $<TARGET_FILE:mspipe>
      ${CMAKE_SOURCE_DIR}/pipelines/train_vocabulary.yaml ${CMAKE_BINARY_DIR}/pipeline_runs/train_vocabulary
      vocabulary.words vocabulary.images vocabulary.descriptors vocabulary.training_s vocabulary.load_ms)
  set_tests_properties(pipeline_train_vocabulary PROPERTIES SKIP_RETURN_CODE 77)
endif()
