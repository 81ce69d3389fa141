// A plugin that offers feature filters, built twice (TEST_FILTER_LIBRARY_a /
// _b) for the catalog test: both offer "shared_name"; each also offers a
// filter of its own.
#include <cstdint>
#include <vector>

#include "mspipe/plugin.hpp"
#include "mspipe/slam/feature_filter.hpp"

namespace {

// Marks every feature at an even index (a): or odd index (b): a recognisable verdict.
template <int Parity>
class ParityFilter : public mspipe::FeatureFilter {
 public:
  explicit ParityFilter(const mspipe::Params& p) : stride_(static_cast<int>(p.integer("stride"))) {}
  void classify(const mspipe::FeatureFilterInput& input, std::vector<std::uint8_t>& dynamic) override {
    for (std::size_t i = Parity; i < input.keypoints.size(); i += static_cast<std::size_t>(stride_)) dynamic[i] = 1;
  }

 private:
  int stride_;
};

#ifdef TEST_FILTER_LIBRARY_a
constexpr int kParity = 0;
constexpr const char* kOwnName = "library_a_only";
#else
constexpr int kParity = 1;
constexpr const char* kOwnName = "library_b_only";
#endif

class Own : public ParityFilter<kParity> {
 public:
  using ParityFilter::ParityFilter;
  static mspipe::FeatureFilterInfo info() {
    return {kOwnName, "test filter", {mspipe::ParamSpec::integer("stride", 2).min(1)}};
  }
};

class Shared : public ParityFilter<kParity> {
 public:
  using ParityFilter::ParityFilter;
  static mspipe::FeatureFilterInfo info() {
    return {"shared_name", "test filter registered by both libraries", {mspipe::ParamSpec::integer("stride", 2)}};
  }
};

}  // namespace

MSPIPE_FEATURE_FILTER(Own)
MSPIPE_FEATURE_FILTER(Shared)
#ifdef TEST_FILTER_LIBRARY_a
MSPIPE_PLUGIN("test_filter_a", "1.0.0")
#else
MSPIPE_PLUGIN("test_filter_b", "1.0.0")
#endif
