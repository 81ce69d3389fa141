// Real tissue texture: an atlas quilted from patches of real laparoscopic
// frames, loaded at run time (their licences forbid copying them into the
// repository), with tool pixels masked out and the frames' own lighting
// flattened so that the renderer's light is the only one.
//
// Evaluation hygiene: frames of the Endoscapes val and test splits are never
// used (a segmentation network is evaluated on those videos); the split is
// read from the dataset's matches.json next to the images, and the official
// test videos are refused even without it.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace mspipe::synthetic {

struct RealTextureOptions {
  bool enabled = true;  ///< false: the procedural texture
  /// A list file (one image path a line, relative to the file; `#` comments,
  /// extra columns ignored), a folder of images, or "auto": the train frames of
  /// texture_candidates.txt in $MSPIPE_DATA/surgical_images, $MSPIPE_DATA, or
  /// shared/data/surgical_images in the working directory or any parent of it.
  std::string source = "auto";
  int max_images = 12;       ///< frames quilted into the atlas
  double organ_tint = 0.45;  ///< 0: the real colours; 1: each organ's base colour with the real detail
  int patch_px = 256;        ///< quilting patch size (texels = real pixels)
};

/// The frames found for a source, and what was refused.
struct TextureImages {
  std::vector<std::string> images;
  std::vector<std::string> masks;  ///< per image; empty string when it has none
  std::string origin;              ///< the resolved source (list file, folder), empty when nothing was found
  int refused_split = 0;           ///< frames left out because they are not in the train split
  std::string problem;             ///< why nothing was found
};

/// Resolves the source; picks at most `max_images` (a seeded choice).
TextureImages find_texture_images(const RealTextureOptions& options, std::uint64_t seed);

/// Whether an Endoscapes frame name (`{video}_{frame}`) may be used: in the
/// train split of `matches_json` (when given) and never of a test video.
bool usable_for_texture(const std::string& frame_stem, const std::string& matches_json_text);

/// The atlas (CV_8UC3 BGR, `size`): patches of the frames with tool and
/// ignore pixels (mask 6, 7, 255) and saturated highlights filled from their
/// surroundings, lighting flattened to a common mean, blended where they
/// overlap. Empty when no frame could be read.
cv::Mat real_tissue_atlas(const TextureImages& images, cv::Size size, int patch_px, std::uint64_t seed);

}  // namespace mspipe::synthetic
