add_subdirectory(util)
add_subdirectory(sensors)
if(NOT MSPIPE_DEV_SKIP_HELPERS)  # TEMP during integration
  add_subdirectory(eval)
endif()
