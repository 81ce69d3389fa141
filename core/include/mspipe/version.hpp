// Versions of the core and of the plugin ABI, and the build fingerprint that
// every plugin reports so that `mspipe plugins` can show what it was built with.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/version.hpp>

#include "mspipe/export.hpp"

#define MSPIPE_VERSION_STRING "0.1.0"

// The plugin ABI version: bump it whenever the Stage API, the payload types or
// anything else a plugin and the core share changes its layout or meaning.
// A test overrides it on the compiler command line to build a mismatched plugin.
#ifndef MSPIPE_ABI_VERSION
#define MSPIPE_ABI_VERSION 3
#endif

#define MSPIPE_STR_(x) #x
#define MSPIPE_STR(x) MSPIPE_STR_(x)

#if defined(__clang__)
#define MSPIPE_COMPILER_STRING "clang " __clang_version__
#elif defined(__GNUC__)
#define MSPIPE_COMPILER_STRING \
  "gcc " MSPIPE_STR(__GNUC__) "." MSPIPE_STR(__GNUC_MINOR__) "." MSPIPE_STR(__GNUC_PATCHLEVEL__)
#else
#define MSPIPE_COMPILER_STRING "unknown compiler"
#endif

#if __has_include(<pcl/pcl_config.h>)
#include <pcl/pcl_config.h>
#define MSPIPE_PCL_STRING "PCL " PCL_VERSION_PRETTY
#else
#define MSPIPE_PCL_STRING "PCL none"
#endif

// Compiler, language level and the versions of the libraries whose types cross
// the plugin boundary. Evaluated where the macro is expanded, so a plugin's
// fingerprint describes the plugin's build, not the core's.
#define MSPIPE_BUILD_FINGERPRINT                                                                                    \
  MSPIPE_COMPILER_STRING "; C++" MSPIPE_STR(__cplusplus) "; Eigen " MSPIPE_STR(EIGEN_WORLD_VERSION) "." MSPIPE_STR( \
      EIGEN_MAJOR_VERSION) "." MSPIPE_STR(EIGEN_MINOR_VERSION) "; OpenCV " CV_VERSION "; " MSPIPE_PCL_STRING

namespace mspipe {

/// The plugin ABI version the core library was built with (a plugin compares
/// its own MSPIPE_ABI_VERSION against this when it is loaded).
MSPIPE_API int core_abi_version();
/// The core library's own build fingerprint.
MSPIPE_API const char* core_build_fingerprint();

}  // namespace mspipe
