// A bag-of-binary-words vocabulary (Galvez-Lopez and Tardos' design): a tree
// built by hierarchical k-means (k-medians on bits) over ORB descriptors, with
// an IDF weight per leaf word; images become sparse L1-normalised TF-IDF
// vectors compared by the L1 score. Saved in a compact little-endian binary
// file that loads in milliseconds.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace mspipe::slam {

/// word id -> weight, L1-normalised
using BowVector = std::map<std::uint32_t, double>;
/// node id (at a chosen level of the tree) -> indexes of the features under
/// it; used to restrict descriptor matching between two images to features
/// that fell in the same node.
using FeatureVector = std::map<std::uint32_t, std::vector<int>>;

struct VocabularyTrainingOptions {
  int branching = 10;  ///< k, >= 2
  int depth = 4;       ///< levels L, >= 1; at most k^L words
  int kmeans_iterations = 10;
  std::uint64_t seed = 1;
  std::string validate() const;
};

class BowVocabulary {
 public:
  BowVocabulary() = default;

  /// `descriptors`: one CV_8U N x 32 matrix per training image (an image's
  /// features count once for IDF). Throws std::invalid_argument on bad input.
  static BowVocabulary train(const std::vector<cv::Mat>& descriptors, const VocabularyTrainingOptions& options);

  /// Throws std::runtime_error naming the file and what is wrong (missing,
  /// not a vocabulary, truncated, wrong version).
  static BowVocabulary load(const std::string& path);
  /// Writes atomically; throws std::runtime_error on failure.
  void save(const std::string& path) const;

  /// The TF-IDF vector of one image, and optionally its feature vector at
  /// `levels_up` levels above the leaves.
  void transform(const cv::Mat& descriptors, BowVector* bow, FeatureVector* features = nullptr,
                 int levels_up = 2) const;

  /// L1 score in [0, 1]: 1 for identical vectors.
  static double score(const BowVector& a, const BowVector& b);

  bool empty() const { return words_ == 0; }
  std::size_t size() const { return words_; }  ///< number of leaf words
  int branching() const { return branching_; }
  int depth() const { return depth_; }
  std::size_t num_nodes() const { return nodes_.size(); }
  /// Inverse document frequency of a word (log N / n_i over the training images).
  double idf(std::uint32_t word_id) const { return idf_.at(word_id); }
  /// The training set's size, as stored in the file.
  std::uint32_t training_images() const { return training_images_; }
  std::uint64_t training_descriptors() const { return training_descriptors_; }

 private:
  // Nodes in breadth-first order: the children of a node are contiguous and
  // follow their parent, so the tree is two arrays (and loads as such).
  struct Node {
    std::uint32_t first_child = 0;  ///< index of the first child (when num_children > 0)
    std::uint32_t num_children = 0;
    std::uint32_t parent = 0;
    std::uint32_t word_id = 0;  ///< valid when num_children == 0
    std::uint32_t level = 0;    ///< 0 at the root
  };
  const std::uint8_t* node_descriptor(std::uint32_t node) const { return &descriptors_[32 * std::size_t{node}]; }
  /// The leaf node a descriptor falls into, and its ancestor at `feature_level`.
  std::uint32_t descend(const std::uint8_t* descriptor, std::uint32_t feature_level, std::uint32_t* feature_node) const;
  void finalize_structure();

  std::vector<Node> nodes_;                ///< nodes_[0] is the root
  std::vector<std::uint8_t> descriptors_;  ///< 32 bytes per node (the root's are zero)
  std::vector<double> idf_;                ///< per word
  std::size_t words_ = 0;
  int branching_ = 0, depth_ = 0;
  std::vector<std::uint32_t> word_nodes_;  ///< word id -> node index
  std::uint32_t training_images_ = 0;
  std::uint64_t training_descriptors_ = 0;
};

}  // namespace mspipe::slam
