// `realism: ideal` (and every realism effect switched off) reproduces the
// scene as it was before the realistic effects existed, byte for byte: the
// hashes below were recorded from that code (commit e73c6bc) by running this
// test with MSPIPE_RECORD_HASHES=1.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <string>
#include <vector>

#include "synthetic_endoscope.hpp"

namespace mspipe::synthetic {
namespace {

/// FNV-1a, 64 bit: enough to tell outputs apart, no dependency.
struct Hash {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  void mat(const cv::Mat& m) {
    const int meta[3] = {m.rows, m.cols, m.empty() ? -1 : m.type()};
    bytes(meta, sizeof(meta));
    for (int r = 0; r < m.rows; ++r) bytes(m.ptr(r), m.cols * m.elemSize());
  }
  void pose(const CameraPose& p) {
    bytes(p.T_world_camera.matrix().data(), sizeof(double) * 16);
    bytes(p.covariance.data(), sizeof(double) * 36);
    bytes(&p.timestamp, sizeof(double));
  }
  std::string hex() const {
    char s[17];
    std::snprintf(s, sizeof(s), "%016llx", static_cast<unsigned long long>(h));
    return s;
  }
};

struct Config {
  const char* name;
  SyntheticEndoscopeOptions options;
};

std::vector<Config> configs() {
  std::vector<Config> c;
  SyntheticEndoscopeOptions mono;  // the stage's defaults of before: 2 instruments, ToF on
  c.push_back({"mono", mono});
  SyntheticEndoscopeOptions stereo;
  stereo.stereo = true;
  stereo.seed = 4;
  c.push_back({"stereo", stereo});
  SyntheticEndoscopeOptions tof;
  tof.tof_noise_std_m = 0.003;
  tof.instruments = 0;
  c.push_back({"tof", tof});
  SyntheticEndoscopeOptions breathing;
  breathing.breathing.enabled = true;
  breathing.breathing.phase_noise_std_rad = 0.2;
  breathing.breathing.direction = Eigen::Vector3d(0.3, 0.2, 1.0);
  c.push_back({"breathing", breathing});
  SyntheticEndoscopeOptions instruments;
  instruments.instruments = 3;
  instruments.instrument_spread = -1;
  instruments.instrument_clearance_m = 0.012;
  instruments.seed = 9;
  c.push_back({"instruments", instruments});
  SyntheticEndoscopeOptions catheter;
  catheter.instruments = 0;
  catheter.tof = false;
  catheter.catheter.enabled = true;
  catheter.motion.rcm = Eigen::Vector3d(0.025, -0.05, 0.16);
  catheter.motion.pivot_amplitude_deg = 1;
  c.push_back({"catheter", catheter});
  SyntheticEndoscopeOptions flat;
  flat.texture = false;
  flat.specular = false;
  flat.width = 320;
  flat.height = 240;
  flat.fx = 300;
  flat.kinematic_rotation_std_deg = 0;
  c.push_back({"flat", flat});
  return c;
}

const std::vector<std::uint64_t> kFrames = {0, 17, 130};

struct Expected {
  const char* config;
  std::uint64_t frame;
  const char* output;
  const char* hash;
};

// Recorded from commit e73c6bc (before issue 21's effects), 7 configurations x 3 frames x 9 outputs.
const Expected kExpected[] = {
    {"mono", 0, "image", "4ada6246ecdc616c"},
    {"mono", 0, "right", "01fe34435afb36ef"},
    {"mono", 0, "depth", "b8bfbb448ffa99b6"},
    {"mono", 0, "labels", "2b6a447a22809b9f"},
    {"mono", 0, "mask", "26b88aa6c218cb87"},
    {"mono", 0, "tof", "fd58a946d50dbe30"},
    {"mono", 0, "kinematics", "0cb692f78c4f9691"},
    {"mono", 0, "groundtruth", "37c08e8fc05b42f4"},
    {"mono", 0, "points", "7743f5c35e210ff4"},
    {"mono", 17, "image", "6f1d12d84dfad2e2"},
    {"mono", 17, "right", "01fe34435afb36ef"},
    {"mono", 17, "depth", "b98656b8033a86d8"},
    {"mono", 17, "labels", "ffdb7e78684fc700"},
    {"mono", 17, "mask", "f0402ecf4b43c88c"},
    {"mono", 17, "tof", "e070ee460e67fc6a"},
    {"mono", 17, "kinematics", "83fe9dd166776763"},
    {"mono", 17, "groundtruth", "aeb10075c0b2c59a"},
    {"mono", 17, "points", "7743f5c35e210ff4"},
    {"mono", 130, "image", "8c961486b658c598"},
    {"mono", 130, "right", "01fe34435afb36ef"},
    {"mono", 130, "depth", "869687660c807bbd"},
    {"mono", 130, "labels", "610daa141f931c9a"},
    {"mono", 130, "mask", "4940a6d74bfc44de"},
    {"mono", 130, "tof", "a1d500b1f834eafe"},
    {"mono", 130, "kinematics", "6feaa2effe6d7384"},
    {"mono", 130, "groundtruth", "bbe90a8a81029f88"},
    {"mono", 130, "points", "7743f5c35e210ff4"},
    {"stereo", 0, "image", "7c47658e395df321"},
    {"stereo", 0, "right", "f5ddf2052c5bd4ee"},
    {"stereo", 0, "depth", "8396227a3cff007e"},
    {"stereo", 0, "labels", "58cef67ac15a0aea"},
    {"stereo", 0, "mask", "63870f98cadab1d4"},
    {"stereo", 0, "tof", "e1fc6a3a6e9d5434"},
    {"stereo", 0, "kinematics", "cdd6e8be0ab14f4d"},
    {"stereo", 0, "groundtruth", "37c08e8fc05b42f4"},
    {"stereo", 0, "points", "b56fb94d0203046b"},
    {"stereo", 17, "image", "3dc8e9d217d6a9e0"},
    {"stereo", 17, "right", "930acea0a08eadd8"},
    {"stereo", 17, "depth", "72b2f64b489454f7"},
    {"stereo", 17, "labels", "3a591161f0c151f3"},
    {"stereo", 17, "mask", "e0aaab050d5af333"},
    {"stereo", 17, "tof", "32ac25fc2c4954bc"},
    {"stereo", 17, "kinematics", "01d378ca51b9b1ef"},
    {"stereo", 17, "groundtruth", "aeb10075c0b2c59a"},
    {"stereo", 17, "points", "b56fb94d0203046b"},
    {"stereo", 130, "image", "9da20ea6a4640d5b"},
    {"stereo", 130, "right", "5bf36dae41f68a0a"},
    {"stereo", 130, "depth", "e6dec3503c1e6e8e"},
    {"stereo", 130, "labels", "f2308b24f082af6f"},
    {"stereo", 130, "mask", "21620dfd3da50e5e"},
    {"stereo", 130, "tof", "a2e144db29c842c9"},
    {"stereo", 130, "kinematics", "cc7cf64a94ade3a2"},
    {"stereo", 130, "groundtruth", "bbe90a8a81029f88"},
    {"stereo", 130, "points", "b56fb94d0203046b"},
    {"tof", 0, "image", "d4ec986c6bcbfeb7"},
    {"tof", 0, "right", "01fe34435afb36ef"},
    {"tof", 0, "depth", "902901fa6b4660f7"},
    {"tof", 0, "labels", "697bd61deefad69c"},
    {"tof", 0, "mask", "3f5bc840348bf39e"},
    {"tof", 0, "tof", "bd9a7e3a1a642ceb"},
    {"tof", 0, "kinematics", "0cb692f78c4f9691"},
    {"tof", 0, "groundtruth", "37c08e8fc05b42f4"},
    {"tof", 0, "points", "7743f5c35e210ff4"},
    {"tof", 17, "image", "06251b4a86c611f6"},
    {"tof", 17, "right", "01fe34435afb36ef"},
    {"tof", 17, "depth", "713b4b9dc8cbfb7d"},
    {"tof", 17, "labels", "5208eee3f2631678"},
    {"tof", 17, "mask", "3f5bc840348bf39e"},
    {"tof", 17, "tof", "13ab0375bcd0ad10"},
    {"tof", 17, "kinematics", "83fe9dd166776763"},
    {"tof", 17, "groundtruth", "aeb10075c0b2c59a"},
    {"tof", 17, "points", "7743f5c35e210ff4"},
    {"tof", 130, "image", "1caaf9f58968c377"},
    {"tof", 130, "right", "01fe34435afb36ef"},
    {"tof", 130, "depth", "e657742d12e2af5b"},
    {"tof", 130, "labels", "1a1ea699c0d976d9"},
    {"tof", 130, "mask", "3f5bc840348bf39e"},
    {"tof", 130, "tof", "12244d9c5f6d26d3"},
    {"tof", 130, "kinematics", "6feaa2effe6d7384"},
    {"tof", 130, "groundtruth", "bbe90a8a81029f88"},
    {"tof", 130, "points", "7743f5c35e210ff4"},
    {"breathing", 0, "image", "bd08ce865f5b2c91"},
    {"breathing", 0, "right", "01fe34435afb36ef"},
    {"breathing", 0, "depth", "a4064aae55aadad4"},
    {"breathing", 0, "labels", "4c121797c2a12535"},
    {"breathing", 0, "mask", "26b88aa6c218cb87"},
    {"breathing", 0, "tof", "1a2a5e3b8f3f98c8"},
    {"breathing", 0, "kinematics", "0cb692f78c4f9691"},
    {"breathing", 0, "groundtruth", "37c08e8fc05b42f4"},
    {"breathing", 0, "points", "3c8a05b1033d7ef9"},
    {"breathing", 17, "image", "ea74427542851bf4"},
    {"breathing", 17, "right", "01fe34435afb36ef"},
    {"breathing", 17, "depth", "3ec2c9b547bbd191"},
    {"breathing", 17, "labels", "82d42b4401365f87"},
    {"breathing", 17, "mask", "f0402ecf4b43c88c"},
    {"breathing", 17, "tof", "c0d6b82cc027c824"},
    {"breathing", 17, "kinematics", "83fe9dd166776763"},
    {"breathing", 17, "groundtruth", "aeb10075c0b2c59a"},
    {"breathing", 17, "points", "dcaf07389977e012"},
    {"breathing", 130, "image", "a71390f260e65a87"},
    {"breathing", 130, "right", "01fe34435afb36ef"},
    {"breathing", 130, "depth", "14b186884937dd6c"},
    {"breathing", 130, "labels", "c0552e6f24b98517"},
    {"breathing", 130, "mask", "4940a6d74bfc44de"},
    {"breathing", 130, "tof", "aa94fc806104a759"},
    {"breathing", 130, "kinematics", "6feaa2effe6d7384"},
    {"breathing", 130, "groundtruth", "bbe90a8a81029f88"},
    {"breathing", 130, "points", "52606e4c14d12e76"},
    {"instruments", 0, "image", "a23519e6fe73f0ca"},
    {"instruments", 0, "right", "01fe34435afb36ef"},
    {"instruments", 0, "depth", "305dae5fe18074fe"},
    {"instruments", 0, "labels", "b20b2eedfdfafec6"},
    {"instruments", 0, "mask", "903290f8e8abe4b1"},
    {"instruments", 0, "tof", "a3d0034a381d930b"},
    {"instruments", 0, "kinematics", "73e65b6aa73747df"},
    {"instruments", 0, "groundtruth", "37c08e8fc05b42f4"},
    {"instruments", 0, "points", "75b71d5b96c11d99"},
    {"instruments", 17, "image", "8ae2884e04f2b92b"},
    {"instruments", 17, "right", "01fe34435afb36ef"},
    {"instruments", 17, "depth", "bb875b37f18d65a2"},
    {"instruments", 17, "labels", "3486381dfda7c8a0"},
    {"instruments", 17, "mask", "9b2206ce8253df14"},
    {"instruments", 17, "tof", "90a646708497f2b8"},
    {"instruments", 17, "kinematics", "04160b6ff212fef0"},
    {"instruments", 17, "groundtruth", "aeb10075c0b2c59a"},
    {"instruments", 17, "points", "75b71d5b96c11d99"},
    {"instruments", 130, "image", "d17138df9ae91182"},
    {"instruments", 130, "right", "01fe34435afb36ef"},
    {"instruments", 130, "depth", "a57372c57461cca0"},
    {"instruments", 130, "labels", "d569fbd06136de11"},
    {"instruments", 130, "mask", "8563cca8a3fe0531"},
    {"instruments", 130, "tof", "9c739d8211fd0bda"},
    {"instruments", 130, "kinematics", "c9187a91980c5351"},
    {"instruments", 130, "groundtruth", "bbe90a8a81029f88"},
    {"instruments", 130, "points", "75b71d5b96c11d99"},
    {"catheter", 0, "image", "aed366e2f7581be9"},
    {"catheter", 0, "right", "01fe34435afb36ef"},
    {"catheter", 0, "depth", "7fc0b24f974c2751"},
    {"catheter", 0, "labels", "81470e9323b9a349"},
    {"catheter", 0, "mask", "3f5bc840348bf39e"},
    {"catheter", 0, "tof", "01fe34435afb36ef"},
    {"catheter", 0, "kinematics", "e8e635d9098329d6"},
    {"catheter", 0, "groundtruth", "284adf7e1100db35"},
    {"catheter", 0, "points", "7743f5c35e210ff4"},
    {"catheter", 17, "image", "3db3d4cd9f221bf3"},
    {"catheter", 17, "right", "01fe34435afb36ef"},
    {"catheter", 17, "depth", "284485657ac9604e"},
    {"catheter", 17, "labels", "6cd30c8c89cf8c0d"},
    {"catheter", 17, "mask", "3f5bc840348bf39e"},
    {"catheter", 17, "tof", "01fe34435afb36ef"},
    {"catheter", 17, "kinematics", "3d18d4bbbdf3b65d"},
    {"catheter", 17, "groundtruth", "26ceba0a3b967cb5"},
    {"catheter", 17, "points", "7743f5c35e210ff4"},
    {"catheter", 130, "image", "52dfa65e91980763"},
    {"catheter", 130, "right", "01fe34435afb36ef"},
    {"catheter", 130, "depth", "f12afc818152864d"},
    {"catheter", 130, "labels", "b4ef8df017d61a6a"},
    {"catheter", 130, "mask", "71d700dd1322b8b1"},
    {"catheter", 130, "tof", "01fe34435afb36ef"},
    {"catheter", 130, "kinematics", "ef5d23fc7cac86d8"},
    {"catheter", 130, "groundtruth", "787a2d66a33bf12e"},
    {"catheter", 130, "points", "7743f5c35e210ff4"},
    {"flat", 0, "image", "62636e8ae0e3517f"},
    {"flat", 0, "right", "01fe34435afb36ef"},
    {"flat", 0, "depth", "61f05655299dabba"},
    {"flat", 0, "labels", "e303276abfdb52b0"},
    {"flat", 0, "mask", "8bedee0f2b345ddf"},
    {"flat", 0, "tof", "fd58a946d50dbe30"},
    {"flat", 0, "kinematics", "3a863fab07829e9b"},
    {"flat", 0, "groundtruth", "37c08e8fc05b42f4"},
    {"flat", 0, "points", "7743f5c35e210ff4"},
    {"flat", 17, "image", "4146de98494ef288"},
    {"flat", 17, "right", "01fe34435afb36ef"},
    {"flat", 17, "depth", "871d832a0a1aaa8e"},
    {"flat", 17, "labels", "df34692b3c1ad8fd"},
    {"flat", 17, "mask", "655cbb3b9bf873b6"},
    {"flat", 17, "tof", "e070ee460e67fc6a"},
    {"flat", 17, "kinematics", "799e7d6384f14048"},
    {"flat", 17, "groundtruth", "aeb10075c0b2c59a"},
    {"flat", 17, "points", "7743f5c35e210ff4"},
    {"flat", 130, "image", "dc9cfb62c5b9ccc9"},
    {"flat", 130, "right", "01fe34435afb36ef"},
    {"flat", 130, "depth", "c43d3e5a5aaaceee"},
    {"flat", 130, "labels", "d5a2fc9942f159a2"},
    {"flat", 130, "mask", "28700bbe067a5ba5"},
    {"flat", 130, "tof", "a1d500b1f834eafe"},
    {"flat", 130, "kinematics", "5e1dee638d11472e"},
    {"flat", 130, "groundtruth", "bbe90a8a81029f88"},
    {"flat", 130, "points", "7743f5c35e210ff4"},
};

/// One hash per output of frame k.
std::vector<std::pair<std::string, std::string>> hashes(const SyntheticEndoscope& gen, std::uint64_t k) {
  const SyntheticSample s = gen.render(k);
  std::vector<std::pair<std::string, std::string>> out;
  auto add = [&](const char* what, const cv::Mat& m) {
    Hash h;
    h.mat(m);
    out.emplace_back(what, h.hex());
  };
  add("image", s.frame.image);
  add("right", s.frame.right);
  add("depth", s.frame.depth);
  add("labels", s.frame.labels);
  add("mask", s.frame.mask);
  add("tof", s.tof.depth);
  Hash kin, gt, pts;
  kin.pose(s.kinematics);
  gt.pose(s.groundtruth);
  out.emplace_back("kinematics", kin.hex());
  out.emplace_back("groundtruth", gt.hex());
  for (const auto& p : *s.points.points) pts.bytes(p.data, sizeof(float) * 3);
  pts.bytes(s.points.labels.data(), s.points.labels.size() * sizeof(s.points.labels[0]));
  out.emplace_back("points", pts.hex());
  return out;
}

void expect_recorded(void (*pin)(SyntheticEndoscopeOptions&)) {
  std::size_t checked = 0;
  for (Config c : configs()) {
    pin(c.options);
    const SyntheticEndoscope gen(c.options);
    for (std::uint64_t k : kFrames)
      for (const auto& [what, hex] : hashes(gen, k)) {
        bool found = false;
        for (const Expected& e : kExpected)
          if (c.name == std::string(e.config) && e.frame == k && what == e.output) {
            EXPECT_EQ(hex, e.hash) << c.name << " frame " << k << " " << what;
            found = true;
            ++checked;
          }
        EXPECT_TRUE(found) << c.name << " " << k << " " << what;
      }
  }
  EXPECT_EQ(checked, std::size(kExpected));
}

TEST(RealismIdeal, IdealReproducesTheFormerSceneByteForByte) {
  expect_recorded([](SyntheticEndoscopeOptions& o) { o.realism = Realism::kIdeal; });
}

TEST(RealismIdeal, EveryEffectSwitchedOffReproducesItToo) {
  expect_recorded([](SyntheticEndoscopeOptions& o) {
    o.realism = Realism::kRealistic;
    o.switch_off_realism();
  });
}

// The hashes see a change: the realistic default does not reproduce them.
TEST(RealismIdeal, TheRealisticDefaultDiffers) {
  SyntheticEndoscopeOptions o;
  o.real_texture.enabled = false;
  const auto h = hashes(SyntheticEndoscope(o), 17);
  EXPECT_NE(h[0].second, kExpected[9].hash);  // mono, frame 17, image
}

TEST(RealismIdeal, RecordHashes) {
  if (!std::getenv("MSPIPE_RECORD_HASHES")) GTEST_SKIP() << "set MSPIPE_RECORD_HASHES=1 to print the table";
  for (const Config& c : configs()) {
    const SyntheticEndoscope gen(c.options);
    for (std::uint64_t k : kFrames)
      for (const auto& [what, hex] : hashes(gen, k))
        std::printf("    {\"%s\", %llu, \"%s\", \"%s\"},\n", c.name, static_cast<unsigned long long>(k), what.c_str(),
                    hex.c_str());
  }
}

}  // namespace
}  // namespace mspipe::synthetic
