# The synthetic endoscopic scene: an object library (plain renderer code and
# its stage) plus its tests, linked into the sensors plugin below.
add_subdirectory(synthetic)

mspipe_add_plugin(sensors
  SOURCES plugin.cpp
          $<TARGET_OBJECTS:mspipe_sensors_synthetic>
  LIBRARIES opencv_imgproc opencv_imgcodecs ${PCL_LIBRARIES})
target_include_directories(mspipe_sensors PRIVATE ${PCL_INCLUDE_DIRS})
