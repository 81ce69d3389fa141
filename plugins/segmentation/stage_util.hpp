// Helpers shared by the segmentation stage adapters (header-only).
#pragma once

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "mspipe/artifact.hpp"
#include "mspipe/error.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::segmentation {

/// Throws ConfigError "<node>: <problem>" when an options struct is invalid.
template <class Options>
void check_options(const StageContext& ctx, const Options& options) {
  if (const auto problem = options.validate(); !problem.empty()) throw ConfigError(ctx.node_name() + ": " + problem);
}

/// Writes an image artifact atomically (PNG by its name).
inline void write_image_artifact(StageContext& ctx, const std::string& name, const cv::Mat& image) {
  AtomicPath file(ctx.artifact_path(name));
  if (!cv::imwrite(file.temp_path().string(), image)) throw Error("cannot write " + file.final_path().string());
  file.commit();
}

/// The frame's name in messages: its source and index.
inline std::string frame_name(const std::string& source, std::uint64_t index) {
  return (source.empty() ? std::string("frame") : source) + " #" + std::to_string(index);
}

}  // namespace mspipe::segmentation
