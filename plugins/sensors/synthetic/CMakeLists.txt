# Placeholder until the synthetic scene lands: an empty object library.
add_library(mspipe_sensors_synthetic OBJECT placeholder.cpp)
target_link_libraries(mspipe_sensors_synthetic PRIVATE mspipe_core)
set_target_properties(mspipe_sensors_synthetic PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
