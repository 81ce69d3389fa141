// specular: a dynamic-feature filter for slam.orb, written out of tree.
// Features on saturated highlights move with the light, not with the tissue.
#include <cstdint>
#include <vector>

#include <mspipe/slam/feature_filter.hpp>

namespace example {

class Specular : public mspipe::FeatureFilter {
 public:
  static mspipe::FeatureFilterInfo info() {
    mspipe::FeatureFilterInfo i("specular", "features on saturated highlights",
                                {mspipe::ParamSpec::integer("min_grey", 250)
                                     .range(0, 255)
                                     .help("grey level from which a pixel is a highlight")},
                                mspipe::FeatureEvidence::kSemantic);
    i.reads_previous = false;  // this frame only: the SLAM may skip frame-to-frame matching
    return i;
  }
  explicit Specular(const mspipe::Params& p) : min_grey_(static_cast<int>(p.integer("min_grey"))) {}

  void classify(const mspipe::FeatureFilterInput& in, std::vector<std::uint8_t>& dynamic) override {
    for (std::size_t i = 0; i < in.keypoints.size(); ++i) {
      const cv::Point p(in.keypoints[i].pt);
      if (p.x >= 0 && p.y >= 0 && p.x < in.grey.cols && p.y < in.grey.rows && in.grey.at<std::uint8_t>(p) >= min_grey_)
        dynamic[i] = 1;
    }
  }

 private:
  int min_grey_;
};

}  // namespace example

MSPIPE_FEATURE_FILTER(example::Specular)
