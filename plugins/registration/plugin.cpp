// Registration stages: a pre-operative model onto the intra-operative reconstruction.
#include "mspipe/plugin.hpp"

MSPIPE_PLUGIN("registration", MSPIPE_VERSION_STRING)
