// Paces a source in real time: items are released when as much wall time has
// passed since the first item as stream time has passed since its timestamp.
// For sources with a `realtime` parameter (replaying at the recorded rate).
#pragma once

#include <chrono>
#include <thread>

namespace mspipe {

class RealtimePacer {
 public:
  /// Sleeps until the item stamped `timestamp_s` is due (the first item is due at once).
  void wait_until_due(double timestamp_s) {
    const auto now = std::chrono::steady_clock::now();
    if (!started_) {
      started_ = true;
      start_ = now;
      first_ = timestamp_s;
      return;
    }
    std::this_thread::sleep_until(start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                               std::chrono::duration<double>(timestamp_s - first_)));
  }

 private:
  bool started_ = false;
  std::chrono::steady_clock::time_point start_;
  double first_ = 0;
};

}  // namespace mspipe
