// Evaluation stages: trajectory accuracy (ATE/RPE) against ground truth.
#include "mspipe/plugin.hpp"

MSPIPE_PLUGIN("eval", MSPIPE_VERSION_STRING)
