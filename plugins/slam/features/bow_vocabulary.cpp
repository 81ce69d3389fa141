#include "features/bow_vocabulary.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>

#include "features/hamming.hpp"
#include "mspipe/artifact.hpp"
#include "mspipe/error.hpp"

namespace mspipe::slam {
namespace {

constexpr std::size_t kDescriptorBytes = 32;
constexpr char kMagic[8] = {'M', 'S', 'P', 'V', 'O', 'C', 'A', 'B'};
constexpr std::uint32_t kVersion = 1;
// magic, version, branching, depth, descriptor bytes, nodes, words, images (u32 each), descriptors (u64)
constexpr std::size_t kHeaderBytes = 8 + 7 * 4 + 8;
constexpr std::size_t kChecksumBytes = 8;

// FNV-1a, 64 bit: catches flipped or zeroed bytes in a file whose size is right.
std::uint64_t fnv1a(const std::uint8_t* data, std::size_t n) {
  std::uint64_t h = 14695981039346656037ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= data[i];
    h *= 1099511628211ULL;
  }
  return h;
}

// Little-endian writers/readers, independent of the host's byte order.
void put_u16(std::string& s, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_u32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_u64(std::string& s, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
std::uint64_t get_u64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(get_u32(p)) | (static_cast<std::uint64_t>(get_u32(p + 4)) << 32);
}

// A uniform double in [0, 1) from the generator's raw output, so training is
// the same with every standard library (distributions are implementation-defined).
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0); }

void check_descriptors(const cv::Mat& d, const char* where) {
  if (d.empty()) return;
  if (d.type() != CV_8UC1 || d.cols != static_cast<int>(kDescriptorBytes)) {
    throw std::invalid_argument(std::string(where) + ": descriptors must be N x 32 CV_8U, got " +
                                std::to_string(d.rows) + " x " + std::to_string(d.cols) + " " +
                                cv::typeToString(d.type()));
  }
}

// Hierarchical k-medians over one flat array of binary descriptors.
class Trainer {
 public:
  Trainer(const std::uint8_t* data, const VocabularyTrainingOptions& options)
      : data_(data), k_(options.branching), iterations_(options.kmeans_iterations), rng_(options.seed) {}

  const std::uint8_t* row(std::uint32_t i) const { return data_ + kDescriptorBytes * i; }

  // Splits `members` into at most k clusters; returns the centres (32 bytes
  // each) and each cluster's members. Fewer than k distinct descriptors: each
  // distinct descriptor is its own cluster.
  void cluster(std::vector<std::uint32_t>& members, std::vector<std::uint8_t>& centres,
               std::vector<std::vector<std::uint32_t>>& groups) {
    centres.clear();
    groups.clear();
    seed_centres(members, centres);
    const std::size_t k = centres.size() / kDescriptorBytes;
    std::vector<std::uint32_t> assignment(members.size(), 0), previous;
    std::vector<std::uint32_t> counts(k * 256);
    for (int it = 0; it < iterations_; ++it) {
      for (std::size_t m = 0; m < members.size(); ++m) {
        const std::uint8_t* d = row(members[m]);
        int best = std::numeric_limits<int>::max();
        std::uint32_t best_c = 0;
        for (std::size_t c = 0; c < k; ++c) {
          const int dist = hamming_256(d, &centres[kDescriptorBytes * c]);
          if (dist < best) {
            best = dist;
            best_c = static_cast<std::uint32_t>(c);
          }
        }
        assignment[m] = best_c;
      }
      if (assignment == previous) break;
      previous = assignment;
      // Bitwise majority of each cluster: the median for binary strings
      // (minimises the sum of Hamming distances).
      std::fill(counts.begin(), counts.end(), 0u);
      std::vector<std::uint32_t> sizes(k, 0);
      for (std::size_t m = 0; m < members.size(); ++m) {
        std::uint32_t* c = &counts[256 * assignment[m]];
        const std::uint8_t* d = row(members[m]);
        ++sizes[assignment[m]];
        for (std::size_t b = 0; b < kDescriptorBytes; ++b)
          for (int bit = 0; bit < 8; ++bit) c[8 * b + bit] += (d[b] >> bit) & 1u;
      }
      for (std::size_t c = 0; c < k; ++c) {
        if (sizes[c] == 0) continue;  // keeps its old centre; dropped below if still empty
        std::uint8_t* centre = &centres[kDescriptorBytes * c];
        for (std::size_t b = 0; b < kDescriptorBytes; ++b) {
          std::uint8_t byte = 0;
          for (int bit = 0; bit < 8; ++bit)
            if (2 * counts[256 * c + 8 * b + bit] > sizes[c]) byte |= static_cast<std::uint8_t>(1u << bit);
          centre[b] = byte;
        }
      }
    }
    std::vector<std::vector<std::uint32_t>> by_centre(k);
    for (std::size_t m = 0; m < members.size(); ++m) by_centre[assignment[m]].push_back(members[m]);
    std::vector<std::uint8_t> kept;
    for (std::size_t c = 0; c < k; ++c) {
      if (by_centre[c].empty()) continue;
      kept.insert(kept.end(), centres.begin() + kDescriptorBytes * c, centres.begin() + kDescriptorBytes * (c + 1));
      groups.push_back(std::move(by_centre[c]));
    }
    centres.swap(kept);
  }

 private:
  // k-means++: the first centre uniformly, each next one with probability
  // proportional to the squared distance to the nearest centre chosen so far.
  void seed_centres(const std::vector<std::uint32_t>& members, std::vector<std::uint8_t>& centres) {
    const std::size_t n = members.size();
    std::vector<double> d2(n, std::numeric_limits<double>::max());
    std::size_t pick = std::min(n - 1, static_cast<std::size_t>(uniform(rng_) * static_cast<double>(n)));
    for (int c = 0; c < k_; ++c) {
      const std::uint8_t* centre = row(members[pick]);
      centres.insert(centres.end(), centre, centre + kDescriptorBytes);
      double total = 0.0;
      for (std::size_t m = 0; m < n; ++m) {
        const double d = hamming_256(row(members[m]), centre);
        d2[m] = std::min(d2[m], d * d);
        total += d2[m];
      }
      if (c + 1 == k_ || total <= 0.0) break;  // every member is on a centre: fewer distinct than k
      double r = uniform(rng_) * total;
      pick = n - 1;
      for (std::size_t m = 0; m < n; ++m) {
        r -= d2[m];
        if (r < 0.0 && d2[m] > 0.0) {
          pick = m;
          break;
        }
      }
      while (d2[pick] <= 0.0) --pick;  // rounding at the end of the sum: take the last candidate with weight
    }
  }

  const std::uint8_t* data_;
  int k_;
  int iterations_;
  std::mt19937_64 rng_;
};

}  // namespace

std::string VocabularyTrainingOptions::validate() const {
  if (branching < 2 || branching > 1000) return "branching = " + std::to_string(branching) + ": must be in [2, 1000]";
  if (depth < 1 || depth > 16) return "depth = " + std::to_string(depth) + ": must be in [1, 16]";
  if (std::pow(static_cast<double>(branching), depth) > 1e8) {
    return "branching = " + std::to_string(branching) + ", depth = " + std::to_string(depth) +
           ": branching^depth must be at most 1e8 words";
  }
  if (kmeans_iterations < 1) return "kmeans_iterations = " + std::to_string(kmeans_iterations) + ": must be >= 1";
  return {};
}

BowVocabulary BowVocabulary::train(const std::vector<cv::Mat>& descriptors, const VocabularyTrainingOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("VocabularyTrainingOptions: " + problem);
  std::size_t total = 0;
  std::uint32_t images = 0;
  for (const cv::Mat& d : descriptors) {
    check_descriptors(d, "BowVocabulary::train");
    total += static_cast<std::size_t>(d.rows);
    if (d.rows > 0) ++images;
  }
  if (total == 0) throw std::invalid_argument("BowVocabulary::train: no descriptors to train on");
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("BowVocabulary::train: more than 2^32 descriptors");
  std::vector<std::uint8_t> data(total * kDescriptorBytes);
  std::size_t offset = 0;
  for (const cv::Mat& d : descriptors) {
    for (int r = 0; r < d.rows; ++r) {
      std::memcpy(&data[offset], d.ptr(r), kDescriptorBytes);
      offset += kDescriptorBytes;
    }
  }

  BowVocabulary v;
  v.branching_ = options.branching;
  v.depth_ = options.depth;
  v.training_images_ = images;
  v.training_descriptors_ = total;
  v.nodes_.push_back(Node{});
  v.descriptors_.assign(kDescriptorBytes, 0);

  // Breadth-first: a node's children are created together, so they are
  // contiguous, and every node comes after its parent.
  Trainer trainer(data.data(), options);
  struct Pending {
    std::uint32_t node;
    std::vector<std::uint32_t> members;
  };
  std::deque<Pending> queue;
  {
    Pending root{0, std::vector<std::uint32_t>(total)};
    for (std::uint32_t i = 0; i < total; ++i) root.members[i] = i;
    queue.push_back(std::move(root));
  }
  std::vector<std::uint8_t> centres;
  std::vector<std::vector<std::uint32_t>> groups;
  while (!queue.empty()) {
    Pending p = std::move(queue.front());
    queue.pop_front();
    trainer.cluster(p.members, centres, groups);
    if (groups.size() < 2) continue;  // all members identical: this node stays a leaf
    const std::uint32_t level = v.nodes_[p.node].level + 1;
    v.nodes_[p.node].first_child = static_cast<std::uint32_t>(v.nodes_.size());
    v.nodes_[p.node].num_children = static_cast<std::uint32_t>(groups.size());
    for (std::size_t g = 0; g < groups.size(); ++g) {
      Node child;
      child.parent = p.node;
      child.level = level;
      const auto id = static_cast<std::uint32_t>(v.nodes_.size());
      v.nodes_.push_back(child);
      v.descriptors_.insert(v.descriptors_.end(), centres.begin() + kDescriptorBytes * g,
                            centres.begin() + kDescriptorBytes * (g + 1));
      if (static_cast<int>(level) < options.depth && groups[g].size() > 1) queue.push_back({id, std::move(groups[g])});
    }
  }
  if (v.nodes_.size() < 2)
    throw std::invalid_argument("BowVocabulary::train: the " + std::to_string(total) +
                                " descriptors have fewer than 2 distinct values");
  v.finalize_structure();

  // IDF over the training images: log(N / n_i), n_i the images with word i.
  std::vector<std::uint32_t> images_with(v.words_, 0), last_image(v.words_, std::numeric_limits<std::uint32_t>::max());
  std::uint32_t image = 0;
  for (const cv::Mat& d : descriptors) {
    if (d.rows == 0) continue;
    for (int r = 0; r < d.rows; ++r) {
      std::uint32_t unused = 0;
      const std::uint32_t word = v.nodes_[v.descend(d.ptr(r), 0, &unused)].word_id;
      if (last_image[word] != image) {
        last_image[word] = image;
        ++images_with[word];
      }
    }
    ++image;
  }
  v.idf_.resize(v.words_);
  for (std::size_t w = 0; w < v.words_; ++w) {
    // A word no training image reaches by descent is as rare as it gets.
    const double n = std::max<std::uint32_t>(1, images_with[w]);
    // Stored as float in the file: round now so a saved and reloaded vocabulary transforms identically.
    v.idf_[w] = static_cast<double>(static_cast<float>(std::log(static_cast<double>(images) / n)));
  }
  return v;
}

void BowVocabulary::finalize_structure() {
  words_ = 0;
  word_nodes_.clear();
  for (std::uint32_t i = 0; i < nodes_.size(); ++i) {
    if (nodes_[i].num_children != 0) continue;
    nodes_[i].word_id = static_cast<std::uint32_t>(words_++);
    word_nodes_.push_back(i);
  }
}

std::uint32_t BowVocabulary::descend(const std::uint8_t* descriptor, std::uint32_t feature_level,
                                     std::uint32_t* feature_node) const {
  std::uint32_t node = 0;
  *feature_node = 0;
  while (nodes_[node].num_children != 0) {
    const Node& n = nodes_[node];
    std::uint32_t best = n.first_child;
    int best_distance = std::numeric_limits<int>::max();
    for (std::uint32_t c = n.first_child; c < n.first_child + n.num_children; ++c) {
      const int d = hamming_256(descriptor, node_descriptor(c));
      if (d < best_distance) {
        best_distance = d;
        best = c;
      }
    }
    node = best;
    if (nodes_[node].level <= feature_level) *feature_node = node;
  }
  return node;
}

void BowVocabulary::transform(const cv::Mat& descriptors, BowVector* bow, FeatureVector* features,
                              int levels_up) const {
  if (empty()) throw std::logic_error("BowVocabulary::transform: the vocabulary is empty (not trained or loaded)");
  check_descriptors(descriptors, "BowVocabulary::transform");
  if (levels_up < 0)
    throw std::invalid_argument("BowVocabulary::transform: levels_up = " + std::to_string(levels_up) +
                                ": must be >= 0");
  if (bow != nullptr) bow->clear();
  if (features != nullptr) features->clear();
  const std::uint32_t feature_level = static_cast<std::uint32_t>(std::max(0, depth_ - levels_up));
  std::vector<std::pair<std::uint32_t, double>> weights;
  weights.reserve(static_cast<std::size_t>(descriptors.rows));
  std::vector<std::pair<std::uint32_t, int>> nodes;
  if (features != nullptr) nodes.reserve(static_cast<std::size_t>(descriptors.rows));
  for (int r = 0; r < descriptors.rows; ++r) {
    std::uint32_t feature_node = 0;
    const Node& leaf = nodes_[descend(descriptors.ptr(r), feature_level, &feature_node)];
    const double w = idf_[leaf.word_id];
    if (w > 0.0) weights.emplace_back(leaf.word_id, w);  // a word in every training image says nothing
    if (features != nullptr) nodes.emplace_back(feature_node, r);
  }
  if (bow != nullptr) {
    // TF-IDF: the term frequency's 1/n cancels in the L1 normalisation.
    std::sort(weights.begin(), weights.end());
    double sum = 0.0;
    auto last = bow->end();
    for (const auto& [word, w] : weights) {
      if (last != bow->end() && last->first == word) {
        last->second += w;
      } else {
        last = bow->emplace_hint(bow->end(), word, w);
      }
      sum += w;
    }
    if (sum > 0.0)
      for (auto& entry : *bow) entry.second /= sum;
  }
  if (features != nullptr) {
    std::sort(nodes.begin(), nodes.end());
    auto last = features->end();
    for (const auto& [node, index] : nodes) {
      if (last == features->end() || last->first != node)
        last = features->emplace_hint(features->end(), node, std::vector<int>{});
      last->second.push_back(index);
    }
  }
}

double BowVocabulary::score(const BowVector& a, const BowVector& b) {
  // For L1-normalised non-negative vectors 1 - |a - b|_1 / 2 = sum of min(a_i, b_i).
  double s = 0.0;
  auto i = a.begin(), j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (i->first < j->first) {
      ++i;
    } else if (j->first < i->first) {
      ++j;
    } else {
      s += std::min(i->second, j->second);
      ++i;
      ++j;
    }
  }
  return std::min(1.0, s);
}

// File layout (little-endian):
//   header: "MSPVOCAB", version, branching, depth, descriptor bytes, nodes, words, training images (u32), training
//           descriptors (u64)
//   per node, breadth-first: number of children (u16)
//   per node but the root: its descriptor (32 bytes)
//   per word (leaves in node order): idf (float32)
//   FNV-1a 64 of everything before it (u64)
// The children of node i are the next num_children nodes after those of nodes 0..i-1, so the tree needs no indexes.
void BowVocabulary::save(const std::string& path) const {
  if (empty()) throw std::logic_error("BowVocabulary::save: the vocabulary is empty");
  std::string s;
  s.reserve(kHeaderBytes + nodes_.size() * (2 + kDescriptorBytes) + words_ * 4 + kChecksumBytes);
  s.append(kMagic, sizeof(kMagic));
  put_u32(s, kVersion);
  put_u32(s, static_cast<std::uint32_t>(branching_));
  put_u32(s, static_cast<std::uint32_t>(depth_));
  put_u32(s, static_cast<std::uint32_t>(kDescriptorBytes));
  put_u32(s, static_cast<std::uint32_t>(nodes_.size()));
  put_u32(s, static_cast<std::uint32_t>(words_));
  put_u32(s, training_images_);
  put_u64(s, training_descriptors_);
  for (const Node& n : nodes_) put_u16(s, static_cast<std::uint16_t>(n.num_children));
  s.append(reinterpret_cast<const char*>(descriptors_.data()) + kDescriptorBytes,
           descriptors_.size() - kDescriptorBytes);
  for (std::size_t w = 0; w < words_; ++w) {
    const float f = static_cast<float>(idf_[w]);
    std::uint32_t bits = 0;
    std::memcpy(&bits, &f, 4);
    put_u32(s, bits);
  }
  put_u64(s, fnv1a(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
  write_file_atomically(path, s);
}

BowVocabulary BowVocabulary::load(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw DataError(path, std::string("cannot open the vocabulary: ") + std::strerror(errno));
  std::vector<std::uint8_t> bytes;
  std::uint8_t chunk[1 << 16];
  std::size_t got = 0;
  while ((got = std::fread(chunk, 1, sizeof(chunk), f)) > 0) bytes.insert(bytes.end(), chunk, chunk + got);
  const bool read_error = std::ferror(f) != 0;
  std::fclose(f);
  if (read_error) throw DataError(path, "cannot read the vocabulary");

  const std::size_t size = bytes.size();
  if (size < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    throw DataError(path, "not an mspipe vocabulary (no MSPVOCAB header)");
  if (size < kHeaderBytes)
    throw DataError(path, "truncated vocabulary: " + std::to_string(size) + " bytes, the header alone has " +
                              std::to_string(kHeaderBytes));
  const std::uint8_t* p = bytes.data() + sizeof(kMagic);
  const std::uint32_t version = get_u32(p), branching = get_u32(p + 4), depth = get_u32(p + 8),
                      descriptor_bytes = get_u32(p + 12), num_nodes = get_u32(p + 16), num_words = get_u32(p + 20),
                      images = get_u32(p + 24);
  const std::uint64_t training_descriptors = get_u64(p + 28);
  if (version != kVersion)
    throw DataError(path, "vocabulary format version " + std::to_string(version) + ", this build reads version " +
                              std::to_string(kVersion));
  if (descriptor_bytes != kDescriptorBytes)
    throw DataError(path, "descriptors of " + std::to_string(descriptor_bytes) + " bytes, expected 32 (ORB)");
  // Depth and branching within what training makes (found by fuzzing: a depth
  // of 2^32-1 became a negative int and overflowed the level arithmetic).
  if (num_nodes < 2 || num_words < 1 || num_words >= num_nodes || branching < 2 || branching > 1000 || depth < 1 ||
      depth > 16)
    throw DataError(path, "inconsistent vocabulary header: " + std::to_string(num_nodes) + " nodes, " +
                              std::to_string(num_words) + " words, branching " + std::to_string(branching) +
                              ", depth " + std::to_string(depth));
  const std::uint64_t expected = kHeaderBytes + std::uint64_t{num_nodes} * 2 +
                                 std::uint64_t{num_nodes - 1} * kDescriptorBytes + std::uint64_t{num_words} * 4 +
                                 kChecksumBytes;
  if (size < expected)
    throw DataError(path, "truncated vocabulary: " + std::to_string(size) + " bytes, expected " +
                              std::to_string(expected) + " for " + std::to_string(num_nodes) + " nodes");
  if (size > expected)
    throw DataError(path, "vocabulary has " + std::to_string(size - expected) + " unexpected trailing bytes");
  if (get_u64(bytes.data() + size - kChecksumBytes) != fnv1a(bytes.data(), size - kChecksumBytes))
    throw DataError(path, "corrupt vocabulary: checksum mismatch");

  BowVocabulary v;
  v.branching_ = static_cast<int>(branching);
  v.depth_ = static_cast<int>(depth);
  v.training_images_ = images;
  v.training_descriptors_ = training_descriptors;
  v.nodes_.resize(num_nodes);
  const std::uint8_t* children = bytes.data() + kHeaderBytes;
  std::uint32_t next = 1;
  for (std::uint32_t i = 0; i < num_nodes; ++i) {
    Node& n = v.nodes_[i];
    n.num_children = get_u16(children + 2 * i);
    if (n.num_children == 0) continue;
    if (i >= next || n.num_children > branching || std::uint64_t{next} + n.num_children > num_nodes ||
        v.nodes_[i].level + 1 > depth)
      throw DataError(path, "corrupt vocabulary tree at node " + std::to_string(i));
    n.first_child = next;
    for (std::uint32_t c = next; c < next + n.num_children; ++c) {
      v.nodes_[c].parent = i;
      v.nodes_[c].level = n.level + 1;
    }
    next += n.num_children;
  }
  if (next != num_nodes)
    throw DataError(path, "corrupt vocabulary tree: " + std::to_string(num_nodes - next) + " orphan nodes");
  v.finalize_structure();
  if (v.words_ != num_words)
    throw DataError(path, "corrupt vocabulary: " + std::to_string(v.words_) + " leaves but the header says " +
                              std::to_string(num_words) + " words");
  const std::uint8_t* descriptors = children + 2 * std::size_t{num_nodes};
  v.descriptors_.resize(std::size_t{num_nodes} * kDescriptorBytes);
  std::memset(v.descriptors_.data(), 0, kDescriptorBytes);
  std::memcpy(v.descriptors_.data() + kDescriptorBytes, descriptors, std::size_t{num_nodes - 1} * kDescriptorBytes);
  const std::uint8_t* weights = descriptors + std::size_t{num_nodes - 1} * kDescriptorBytes;
  v.idf_.resize(num_words);
  for (std::uint32_t w = 0; w < num_words; ++w) {
    const std::uint32_t bits = get_u32(weights + 4 * std::size_t{w});
    float idf = 0.0f;
    std::memcpy(&idf, &bits, 4);
    if (!std::isfinite(idf) || idf < 0.0f)
      throw DataError(path, "corrupt vocabulary: weight of word " + std::to_string(w));
    v.idf_[w] = idf;
  }
  return v;
}

}  // namespace mspipe::slam
