// Calibration: cameras (chessboard, dot grid), boards and frames (ArUco,
// touched points), hand-eye (AX=XB and the thesis's point-based method),
// ToF tool tip and ToF-to-RGB extrinsics.
#include "mspipe/plugin.hpp"

MSPIPE_PLUGIN("calibration", MSPIPE_VERSION_STRING)
