// Interruptions of the endoscope's view, as surgery has them (issue 25), with
// ground truth: the endoscope withdrawn along its port and reinserted (to
// clean the lens), a lens blackout (blood on the lens), smoke washing the
// image out, an instrument passing right in front of the lens, dropped frames,
// the frame rate cut to 1-2 Hz, and the view coming back elsewhere (the
// endoscope re-aimed while the lens was blind, then pivoted back in view: a
// place the SLAM must map anew and later join to the old map). One interruption per scene, over
// [start_s, end_s); the arm's kinematics and the ground truth go on throughout.
//
// The withdrawal is a camera motion (RcmMotion pulls the shaft back by
// withdrawal_m: out over the first quarter, held the middle half, back in the
// last quarter); its images are black while the tip is inside the port.
// Blackout, smoke and occlusion change the images (and the RGB-D depth, which
// fails where the image does); dropped frames and a low rate drop whole frames
// (frame_delivered), so the SLAM sees a gap in the timestamps.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "mspipe/payloads/frame.hpp"

namespace mspipe::synthetic {

enum class InterruptionKind { kNone, kWithdrawal, kBlackout, kSmoke, kOcclusion, kDroppedFrames, kLowRate, kElsewhere };

/// "none", "withdrawal", "blackout", "smoke", "occlusion", "dropped_frames", "low_rate", "elsewhere".
const char* to_string(InterruptionKind kind);
/// The kind named `name`; false when none is.
bool parse_interruption_kind(const std::string& name, InterruptionKind* kind);

struct InterruptionOptions {
  InterruptionKind kind = InterruptionKind::kNone;
  double start_s = 3.0;  ///< >= 0
  double end_s = 5.0;    ///< > start_s: the view is back from here on
  /// Withdrawal: how far the shaft is pulled back (m); the tip leaves the
  /// body when this exceeds the insertion (7.5 +- 1 cm by default), > 0.
  double withdrawal_m = 0.09;
  /// Withdrawal: the image is black while the tip is less than this past the
  /// RCM (inside the port), >= 0.
  double port_depth_m = 0.015;
  double smoke_density = 0.9;       ///< smoke: share of the image the haze replaces at its thickest, (0, 1]
  double occlusion_fraction = 0.9;  ///< occlusion: share of the view the instrument covers, (0, 1]
  double low_rate_hz = 1.5;         ///< low rate: the frame rate during the interval, > 0
  /// Elsewhere: the lens blind over the interval while the shaft tilts
  /// reaim_deg further about the RCM (smoothstep), the view back
  /// there at end_s and held reaim_hold_s, then turned back in view over
  /// reaim_back_s to the path it left. reaim_deg in (0, 60], the times > 0.
  double reaim_deg = 25.0;
  double reaim_hold_s = 1.5;
  double reaim_back_s = 1.5;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
  bool active(double t) const { return kind != InterruptionKind::kNone && t >= start_s && t < end_s; }
};

/// Whether frame k (stamped t, of a `rate_hz` stream) reaches the SLAM:
/// false inside a dropped-frames interval, and for all but one frame in
/// rate_hz / low_rate_hz inside a low-rate one.
bool frame_delivered(const InterruptionOptions& o, std::uint64_t k, double t, double rate_hz);

/// How much of the interruption is in effect at t, in [0, 1]: ramps of
/// `ramp_s` in and out (smoke thickening, an instrument sliding in).
double interruption_strength(const InterruptionOptions& o, double t, double ramp_s);

/// Whether nothing reaches the lens at t: a blackout, the re-aiming of
/// "elsewhere", or a withdrawn tip inside the port (`insertion_m`: the tip's distance past the RCM). The
/// colour, depth and ToF images are then empty of the scene.
bool lens_blind(const InterruptionOptions& o, double t, double insertion_m);

/// Changes a rendered frame for blackout, smoke, occlusion and a withdrawn
/// tip inside the port (`insertion_m`: the tip's distance past the RCM at t):
/// images (left and right), the RGB-D depth (no depth where the image fails),
/// labels and mask (the occluding instrument is labelled `instrument_label`
/// and masked). Deterministic in (seed, frame index).
void apply_interruption(const InterruptionOptions& o, double t, double insertion_m, std::uint64_t seed,
                        int instrument_label, Frame& frame);

}  // namespace mspipe::synthetic
