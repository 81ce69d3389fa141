#include "mspipe/plugin.hpp"

MSPIPE_PLUGIN("testing", "1.0.0")
