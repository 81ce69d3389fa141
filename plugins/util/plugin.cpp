// Generic stages: signal sources, pass-through, statistics, CSV writer.
#include "mspipe/plugin.hpp"

MSPIPE_PLUGIN("util", MSPIPE_VERSION_STRING)
