add_subdirectory(util)
add_subdirectory(sensors)
add_subdirectory(eval)
add_subdirectory(calibration)
