// Default sanitizer options of a sanitizer build (-DMSPIPE_SANITIZE=address,...),
// linked into every target so that `mspipe run` and every test get them
// without ASAN_OPTIONS or LSAN_OPTIONS (those still override them). The
// runtime calls these hooks from the executable, which defines them first.

extern "C" const char* __asan_default_options();
extern "C" const char* __lsan_default_suppressions();

extern "C" const char* __asan_default_options() {
  // With GCC 12 and glibc 2.36, LeakSanitizer's tracer dies at exit scanning
  // an unmapped range ("Tracer caught signal 11", in ScanRangeForPointers)
  // once plugins are dlopen'ed and kept; not intercepting __tls_get_addr
  // stops it, as for the misread dynamic TLS of google/sanitizers#1322.
  // Without the interception, memory reachable only from a plugin's dynamic
  // TLS may be reported as a leak, never missed.
  return "intercept_tls_get_addr=0";
}

extern "C" const char* __lsan_default_suppressions() {
  // Only leaks inside the Debian libraries we link belong here, each with its
  // reason; a leak in our code is a bug to fix, never to list.
  // PCL 1.13's Poisson reconstruction never frees BSplineData's dot tables
  // (about 260 KB per reconstruction; fixed upstream in PCL 1.14, PR #5832).
  return "leak:pcl::poisson::BSplineData\n";
}

#if defined(__SANITIZE_THREAD__)
#include <dlfcn.h>

namespace {
// OpenCV's parallel_for_ runs on Debian's TBB, built without ThreadSanitizer:
// how TBB hands work to its threads and waits for them is invisible, so every
// parallel_for_ body (ours: the renderer's rows, ...) raced with its caller in
// the reports (85 in the first frames of a SLAM run, all under parallel_for_).
// OpenCV on one thread runs those bodies on the calling thread; what is
// checked is our own threads (the runner's nodes, local mapping, loop
// closing). Looked up at run time: not every target of this build links OpenCV.
const bool opencv_single_threaded = [] {
  using SetNumThreads = void (*)(int);
  if (void* f = dlsym(RTLD_DEFAULT, "_ZN2cv13setNumThreadsEi")) reinterpret_cast<SetNumThreads>(f)(1);
  return true;
}();
}  // namespace

extern "C" const char* __tsan_default_options();
extern "C" const char* __tsan_default_suppressions();

extern "C" const char* __tsan_default_options() {
  // Both threads' stacks for a lock-order report; a longer history so the
  // earlier access of a race in a long SLAM run is still known.
  return "second_deadlock_stack=1 history_size=4";
}

extern "C" const char* __tsan_default_suppressions() {
  // Only the internals of Debian libraries built without ThreadSanitizer
  // belong here (their own synchronisation is invisible to it), each with its
  // reason; a race with one of our frames on the stack is a bug to fix.
  // GDAL (loaded by OpenCV's imgcodecs) takes two of its own CPL mutexes in
  // both orders on one thread, in a stage's finish() where the run writes its
  // PNGs: a lock-order report between GDAL's internal mutexes only (the frames
  // between ours and CPLAcquireMutex are GDAL's and OpenCV's).
  return "deadlock:libgdal.so\n";
}
#endif
