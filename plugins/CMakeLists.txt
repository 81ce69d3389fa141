add_subdirectory(util)
add_subdirectory(sensors)
add_subdirectory(eval)
if(NOT MSPIPE_DEV_SKIP_CALIBRATION)  # TEMP while the calibration stages are written
  add_subdirectory(calibration)
endif()
