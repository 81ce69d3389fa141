#include "object_error.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mspipe::tasks {
namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

ObjectErrorSample object_error(const TrackedObject& estimate, const TrackedObject& truth) {
  ObjectErrorSample s;
  s.time = estimate.timestamp;
  if (!estimate.valid || !truth.valid) return s;
  if (estimate.frame != truth.frame)
    throw std::invalid_argument("object '" + estimate.name + "' is in frame '" + estimate.frame +
                                "' but its ground truth is in frame '" + truth.frame + "'");
  s.tracked = true;
  s.error = (estimate.position - truth.position).norm();
  if (estimate.pixel.allFinite() && truth.pixel.allFinite()) s.pixel_error = (estimate.pixel - truth.pixel).norm();
  return s;
}

ObjectErrorSummary summarise(const std::vector<ObjectErrorSample>& samples) {
  ObjectErrorSummary r;
  r.samples = static_cast<int>(samples.size());
  std::vector<double> errors, pixels;
  for (const ObjectErrorSample& s : samples) {
    if (!s.tracked) continue;
    ++r.tracked;
    errors.push_back(s.error);
    if (std::isfinite(s.pixel_error)) pixels.push_back(s.pixel_error);
  }
  if (r.samples > 0) r.tracked_fraction = static_cast<double>(r.tracked) / r.samples;
  if (!errors.empty()) {
    r.median = median(errors);
    r.max = *std::max_element(errors.begin(), errors.end());
    double sum = 0.0;
    for (double e : errors) sum += e;
    r.mean = sum / static_cast<double>(errors.size());
  }
  if (!pixels.empty()) {
    r.pixel_median = median(pixels);
    r.pixel_max = *std::max_element(pixels.begin(), pixels.end());
  }
  return r;
}

}  // namespace mspipe::tasks
