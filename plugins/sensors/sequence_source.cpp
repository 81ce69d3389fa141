#include "sequence_source.hpp"

#include <thread>

#include "mspipe/error.hpp"
#include "mspipe/io/calibration_yaml.hpp"

namespace mspipe::sensors {

std::size_t SourceOptions::expected_count(std::size_t size) const {
  std::size_t end = size;
  if (last >= 0)
    end = size == 0 ? static_cast<std::size_t>(last) + 1 : std::min(size, static_cast<std::size_t>(last) + 1);
  if (end == 0 || end <= first) return 0;
  return (end - first + stride - 1) / stride;
}

StageSpec& add_source_params(StageSpec& spec) {
  return spec.param(ParamSpec::integer("first", 0).min(0).help("index of the first frame used"))
      .param(ParamSpec::integer("last", -1).min(-1).help("index of the last frame used (inclusive); -1: to the end"))
      .param(ParamSpec::integer("stride", 1).min(1).help("use every stride-th frame"))
      .param(ParamSpec::flag("realtime", false).help("pace frames by their timestamps instead of as fast as possible"))
      .param(ParamSpec::path("calibration", "")
                 .help("calibration YAML (camera_matrix, distortion_coefficients[, stereo R, T]) to undistort or "
                       "rectify with; replaces the dataset's camera models"))
      .param(
          ParamSpec::flag("undistort", false).help("undistort (stereo: rectify) with the dataset's own camera models"));
}

SourceOptions read_source_options(const Params& p) {
  SourceOptions o;
  o.first = static_cast<std::size_t>(p.integer("first"));
  o.last = p.integer("last");
  o.stride = static_cast<std::size_t>(p.integer("stride"));
  o.realtime = p.flag("realtime");
  o.calibration = p.path("calibration");
  o.undistort = p.flag("undistort");
  if (o.last >= 0 && static_cast<std::size_t>(o.last) < o.first)
    throw ConfigError("'last' (" + std::to_string(o.last) + ") is before 'first' (" + std::to_string(o.first) + ")");
  return o;
}

StageSpec& add_intrinsics_params(StageSpec& spec) {
  for (const char* k : {"fx", "fy"})
    spec.param(ParamSpec::real(k).optional().greater_than(0).unit("px").help("focal length"));
  for (const char* k : {"cx", "cy"}) spec.param(ParamSpec::real(k).optional().unit("px").help("principal point"));
  return spec;
}

std::optional<CameraModel> read_intrinsics(const Params& p) {
  const bool any = p.has("fx") || p.has("fy") || p.has("cx") || p.has("cy");
  if (!any) return std::nullopt;
  if (!(p.has("fx") && p.has("fy") && p.has("cx") && p.has("cy")))
    throw ConfigError("give all four intrinsics fx, fy, cx, cy, or none");
  CameraModel c;
  c.fx = p.real("fx");
  c.fy = p.real("fy");
  c.cx = p.real("cx");
  c.cy = p.real("cy");
  return c;
}

StageSpec SequenceSource::base_spec(const std::string& type, const std::string& summary) {
  StageSpec spec(type, summary);
  spec.output<Frame>("frames", "the selected frames, in order")
      .output<Trajectory>("groundtruth", "the dataset's ground truth in the camera frame, once (when it has one)");
  return add_source_params(spec);
}

void SequenceSource::configure(const Params& params) {
  options_ = read_source_options(params);
  sequence_ = open(params);
  if (!options_.calibration.empty()) {
    const Calibration cal = read_calibration_file(options_.calibration);
    if (cal.cameras.empty()) throw DataError(options_.calibration, "holds no camera to undistort with");
    if (cal.cameras.size() > 1)
      rectifier_.emplace(cal.cameras[0], cal.cameras[1], cal.transforms.at("cam0_cam1"));
    else
      rectifier_.emplace(cal.cameras[0]);
  } else if (options_.undistort) {
    rectifier_from_data_ = true;  // built from the first frame's camera models
  }
  context().expect_items(options_.expected_count(sequence_->size()));
}

Flow SequenceSource::process(const Inputs&, Outputs& out) {
  std::optional<Frame> frame;
  if (!context().stop_requested()) {
    while (!options_.past_end(next_, sequence_->size()) && !options_.selected(next_)) ++next_;
    if (!options_.past_end(next_, sequence_->size())) frame = sequence_->read(next_++);
  }
  if (frame && rectifier_from_data_ && !rectifier_) {
    if (frame->kind() == Frame::Kind::kStereo)
      rectifier_.emplace(frame->camera, frame->camera_right, frame->T_left_right);
    else
      rectifier_.emplace(frame->camera);
  }
  if (!groundtruth_sent_) {
    // After the first frame, so that a rectified camera's ground truth is rotated with it.
    groundtruth_sent_ = true;
    if (auto gt = sequence_->groundtruth()) {
      if (rectifier_)
        for (auto& p : gt->poses)
          p.T_world_camera.linear() = p.T_world_camera.linear() * rectifier_->R_left_rect_raw().transpose();
      out.emit("groundtruth", std::move(*gt));
    }
  }
  if (!frame) return Flow::kEndOfStream;
  frame->index = emitted_++;
  if (rectifier_) frame = rectifier_->apply(*frame);
  if (options_.realtime) pacer_.wait_until_due(frame->timestamp);
  const double t = frame->timestamp;
  out.emit("frames", std::move(*frame), t);
  return Flow::kContinue;
}

}  // namespace mspipe::sensors
