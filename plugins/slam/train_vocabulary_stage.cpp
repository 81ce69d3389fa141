// slam.train_vocabulary: trains a bag-of-binary-words vocabulary from the ORB
// features of a stream of frames (stage adapter over orb_extractor.hpp and
// bow_vocabulary.hpp).
#include <chrono>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "features/bow_vocabulary.hpp"
#include "features/orb_extractor.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::slam {
namespace {

namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class TrainVocabularyStage : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("slam.train_vocabulary", "Trains a bag-of-binary-words vocabulary from the frames' ORB features")
        .description(
            "Extracts ORB features with the SLAM's extractor (8 levels, factor 1.2, FAST 20/7 in 30 px cells, "
            "quadtree distribution) from the image of every frame (the left image of stereo frames; the frame's "
            "mask is respected), and at end of stream builds the vocabulary tree by "
            "hierarchical k-medians (k-means++ seeding, seeded) with TF-IDF weights, and writes it atomically "
            "to 'output' (default: vocabulary.msvoc in the run folder). The file is reloaded to check it. "
            "Metrics: <node>.words, .nodes, .images, .descriptors, .training_s, .file_bytes, .load_ms.")
        .input<Frame>("frames", "images to learn from (CV_8UC1 grey, BGR or BGRA)")
        .param(ParamSpec::integer("branching", 10).range(2, 1000).help("k: children per node"))
        .param(ParamSpec::integer("depth", 4).range(1, 16).help("L: levels below the root; at most k^L words"))
        .param(ParamSpec::integer("features_per_image", 1000).range(1, 100000).help("ORB features per image"))
        .param(ParamSpec::integer("kmeans_iterations", 10).range(1, 1000).help("k-medians iterations per node"))
        .param(ParamSpec::integer("seed", 1).min(0).help("k-means++ seeding"))
        .param(ParamSpec::path("output", "")
                   .help("vocabulary file to write (.msvoc); '': vocabulary.msvoc in the run folder"));
  }

  void configure(const Params& p) override {
    training_.branching = static_cast<int>(p.integer("branching"));
    training_.depth = static_cast<int>(p.integer("depth"));
    training_.kmeans_iterations = static_cast<int>(p.integer("kmeans_iterations"));
    training_.seed = static_cast<std::uint64_t>(p.integer("seed"));
    if (const std::string problem = training_.validate(); !problem.empty()) throw ConfigError(problem);
    OrbExtractorOptions orb;
    orb.num_features = static_cast<int>(p.integer("features_per_image"));
    extractor_ = std::make_unique<OrbExtractor>(orb);
    output_ = p.path("output").empty() ? context().artifact_path("vocabulary.msvoc") : fs::path(p.path("output"));
  }

  Flow process(const Inputs& in, Outputs&) override {
    const auto frame = in.get<Frame>("frames");
    const std::string name = frame->source.empty() ? "frame " + std::to_string(frame->index) : frame->source;
    cv::Mat grey;
    switch (frame->image.type()) {
      case CV_8UC1:
        grey = frame->image;
        break;
      case CV_8UC3:
        cv::cvtColor(frame->image, grey, cv::COLOR_BGR2GRAY);
        break;
      case CV_8UC4:
        cv::cvtColor(frame->image, grey, cv::COLOR_BGRA2GRAY);
        break;
      default:
        throw DataError(name,
                        "image type " + cv::typeToString(frame->image.type()) + ": expected 8-bit grey, BGR or BGRA");
    }
    cv::Mat mask;
    if (!frame->mask.empty()) {
      if (frame->mask.type() != CV_8UC1 || frame->mask.size() != grey.size())
        throw DataError(name, "mask is not CV_8UC1 of the image's size");
      mask = frame->mask;
    }
    OrbFeatures features = extractor_->extract(grey, mask);
    if (features.descriptors.rows == 0) {
      context().warn(name + ": no ORB features, image skipped");
      return Flow::kContinue;
    }
    descriptors_.push_back(features.descriptors);
    total_ += static_cast<std::size_t>(features.descriptors.rows);
    return Flow::kContinue;
  }

  void finish(Outputs&) override {
    auto& ctx = context();
    if (descriptors_.empty()) throw DataError("input 'frames'", "no image with ORB features to train on");
    const auto start = std::chrono::steady_clock::now();
    BowVocabulary vocabulary;
    try {
      vocabulary = BowVocabulary::train(descriptors_, training_);
    } catch (const std::invalid_argument& e) {
      throw DataError("input 'frames'", e.what());
    }
    const double training_s = seconds_since(start);
    vocabulary.save(output_.string());
    const auto load_start = std::chrono::steady_clock::now();
    const BowVocabulary reloaded = BowVocabulary::load(output_.string());
    const double load_ms = 1e3 * seconds_since(load_start);
    if (reloaded.size() != vocabulary.size()) throw Error("reloading " + output_.string() + " gave another vocabulary");

    ctx.metric("words", static_cast<double>(vocabulary.size()));
    ctx.metric("nodes", static_cast<double>(vocabulary.num_nodes()));
    ctx.metric("images", static_cast<double>(descriptors_.size()));
    ctx.metric("descriptors", static_cast<double>(total_));
    ctx.metric("training_s", training_s);
    ctx.metric("file_bytes", static_cast<double>(fs::file_size(output_)));
    ctx.metric("load_ms", load_ms);
    ctx.metric("file", output_.string());
    ctx.info("vocabulary of " + std::to_string(vocabulary.size()) + " words from " +
             std::to_string(descriptors_.size()) + " images written to " + output_.string());
  }

 private:
  VocabularyTrainingOptions training_;
  std::unique_ptr<OrbExtractor> extractor_;
  fs::path output_;
  std::vector<cv::Mat> descriptors_;
  std::size_t total_ = 0;
};

}  // namespace
}  // namespace mspipe::slam

MSPIPE_STAGE(mspipe::slam::TrainVocabularyStage)
