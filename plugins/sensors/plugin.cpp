// Sensor sources: dataset readers, the synthetic endoscopic scene, ToF+stereo
// fusion and recording.
#include "mspipe/plugin.hpp"

MSPIPE_PLUGIN("sensors", MSPIPE_VERSION_STRING)
