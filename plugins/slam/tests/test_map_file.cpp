// Map files: a saved and reloaded map has the same content; a later run
// localises in it; every kind of bad file gives a clear error naming it.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include <unistd.h>

#include "map_files/map_file.hpp"
#include "mspipe/error.hpp"
#include "path_scene.hpp"
#include "place_recognition/relocalizer.hpp"
#include "slam_system.hpp"

namespace mspipe::slam {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mspipe_map_file_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

// The message of the DataError thrown by `f`, "" when none is.
template <typename F>
std::string data_error(F f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& message, const std::string& part) { return message.find(part) != std::string::npos; }

// A file with its format version replaced and its checksum recomputed: what
// another build would have written, when the layouts are the same.
std::string with_version(std::string bytes, std::uint32_t version) {
  for (int i = 0; i < 4; ++i) bytes[8 + static_cast<std::size_t>(i)] = static_cast<char>(version >> (8 * i));
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64 of everything before the checksum
  for (std::size_t i = 0; i + 8 < bytes.size(); ++i) {
    h ^= static_cast<std::uint8_t>(bytes[i]);
    h *= 0x100000001b3ull;
  }
  for (int i = 0; i < 8; ++i) bytes[bytes.size() - 8 + static_cast<std::size_t>(i)] = static_cast<char>(h >> (8 * i));
  return bytes;
}

// A map with everything a file must carry: culled keyframes (re-parented
// spanning tree, points whose first keyframe is gone), a loop edge,
// kinematics, rejected features, segmentation labels (on all keyframes but one).
class MapFileTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    map_ = new Map;
    mapper_ = new testing::GroundTruthMapper(*map_, testing::test_vocabulary());
    testing::LoopMapOptions o;
    o.turns = 0.5;
    const std::vector<KeyFramePtr> kfs = testing::build_loop_map(*mapper_, o);
    std::lock_guard<std::mutex> lock(map_->mutex());
    ASSERT_TRUE(map_->erase_keyframe(kfs[3]));
    ASSERT_TRUE(map_->erase_keyframe(kfs[8]));
    kfs[0]->loop_edges[kfs[15]->id] = kfs[15];
    kfs[15]->loop_edges[kfs[0]->id] = kfs[0];
    kfs[0]->not_erase = kfs[15]->not_erase = true;
    kfs[5]->has_kinematics = true;
    kfs[5]->kinematic_T_world_camera = mapper_->truth().at(kfs[5]->id);
    kfs[6]->features.rejected[7] = 1;
    for (const KeyFramePtr& k : map_->keyframes()) {
      if (k == kfs[1]) continue;
      std::vector<std::uint16_t>& labels = k->features.labels;
      labels.resize(k->features.size());
      for (std::size_t i = 0; i < labels.size(); ++i) labels[i] = static_cast<std::uint16_t>((i / 40) % 9);
      labels.front() = 1000;  // beyond one byte
    }
    // Connections as the loader rebuilds them (from the observations).
    for (const KeyFramePtr& k : map_->keyframes()) k->update_connections();
  }
  static void TearDownTestSuite() {
    delete mapper_;
    delete map_;
  }
  static Map* map_;
  static testing::GroundTruthMapper* mapper_;
};
Map* MapFileTest::map_ = nullptr;
testing::GroundTruthMapper* MapFileTest::mapper_ = nullptr;

void expect_same_matrix(const cv::Mat& a, const cv::Mat& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.type(), b.type());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST_F(MapFileTest, RoundTripKeepsTheContent) {
  const fs::path dir = temp_dir("roundtrip");
  const std::string path = (dir / "map.msmap").string();
  const MapFileHeader saved = save_map(path, *map_, SensorMode::kRgbd, testing::test_vocabulary());
  EXPECT_EQ(fs::file_size(path), saved.bytes);
  // Atomic write: nothing but the file is left in the folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);

  Map loaded;
  const LoadedMap info = load_map(path, loaded, testing::test_vocabulary());
  EXPECT_EQ(info.header.mode, SensorMode::kRgbd);
  std::lock_guard<std::mutex> lock_a(map_->mutex());
  std::lock_guard<std::mutex> lock_b(loaded.mutex());
  ASSERT_EQ(loaded.num_keyframes(), map_->num_keyframes());
  ASSERT_EQ(loaded.num_points(), map_->num_points());
  EXPECT_EQ(info.header.keyframes, map_->num_keyframes());
  EXPECT_EQ(info.camera->fx, map_->keyframes().front()->camera->fx);
  EXPECT_EQ(info.camera->bf, map_->keyframes().front()->camera->bf);
  EXPECT_EQ(info.camera->th_depth, map_->keyframes().front()->camera->th_depth);

  for (const KeyFramePtr& a : map_->keyframes()) {
    const KeyFramePtr b = loaded.keyframe(a->id);
    ASSERT_TRUE(b) << "keyframe " << a->id;
    EXPECT_EQ(b->frame_id, a->frame_id);
    EXPECT_EQ(b->timestamp, a->timestamp);
    EXPECT_LT((b->T_cw().matrix() - a->T_cw().matrix()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(b->origin, a->origin);
    EXPECT_EQ(b->not_erase, a->not_erase);
    EXPECT_EQ(b->has_kinematics, a->has_kinematics);
    if (a->has_kinematics) {
      EXPECT_LT((b->kinematic_T_world_camera.matrix() - a->kinematic_T_world_camera.matrix()).norm(), 1e-15);
    }
    ASSERT_EQ(b->features.size(), a->features.size());
    for (std::size_t i = 0; i < a->features.size(); ++i) {
      EXPECT_EQ(b->features.keys[i].pt, a->features.keys[i].pt);
      EXPECT_EQ(b->features.keys_un[i].pt, a->features.keys_un[i].pt);
      EXPECT_EQ(b->features.keys[i].octave, a->features.keys[i].octave);
      EXPECT_EQ(b->features.keys[i].angle, a->features.keys[i].angle);
      EXPECT_EQ(b->features.right_u[i], a->features.right_u[i]);
      EXPECT_EQ(b->features.depth[i], a->features.depth[i]);
      EXPECT_EQ(b->features.rejected[i], a->features.rejected[i]);
      const MapPointPtr& pa = a->points[i];
      const MapPointPtr& pb = b->points[i];
      ASSERT_EQ(static_cast<bool>(pa && !pa->bad()), static_cast<bool>(pb)) << "keyframe " << a->id << " feature " << i;
      if (pb) {
        EXPECT_EQ(pb->id, pa->id);
      }
    }
    EXPECT_EQ(b->features.labels, a->features.labels) << "keyframe " << a->id;
    expect_same_matrix(b->features.descriptors, a->features.descriptors);
    EXPECT_EQ(b->features.bow, a->features.bow);
    EXPECT_EQ(b->features.feature_vector, a->features.feature_vector);
    // Covisibility rebuilt, spanning tree and loop edges as saved.
    ASSERT_EQ(b->connections().size(), a->connections().size()) << "keyframe " << a->id;
    for (const auto& [id, entry] : a->connections()) EXPECT_EQ(b->weight(id), entry.second);
    EXPECT_EQ(b->parent() ? b->parent()->id : kNoId, a->parent() ? a->parent()->id : kNoId);
    ASSERT_EQ(b->children().size(), a->children().size()) << "keyframe " << a->id;
    for (const auto& [id, child] : a->children()) EXPECT_EQ(b->children().count(id), 1u);
    ASSERT_EQ(b->loop_edges.size(), a->loop_edges.size());
    for (const auto& [id, l] : a->loop_edges) EXPECT_EQ(b->loop_edges.count(id), 1u);
  }
  std::map<std::uint64_t, MapPointPtr> loaded_points;
  for (const MapPointPtr& p : loaded.points()) loaded_points[p->id] = p;
  for (const MapPointPtr& a : map_->points()) {
    const auto it = loaded_points.find(a->id);
    ASSERT_NE(it, loaded_points.end()) << "point " << a->id;
    const MapPoint& b = *it->second;
    EXPECT_EQ(b.position, a->position);
    EXPECT_EQ(b.normal, a->normal);
    EXPECT_EQ(b.min_distance, a->min_distance);
    EXPECT_EQ(b.max_distance, a->max_distance);
    EXPECT_EQ(b.colour, a->colour);
    EXPECT_EQ(b.visible, a->visible);
    EXPECT_EQ(b.found, a->found);
    EXPECT_EQ(b.num_observations(), a->num_observations());
    EXPECT_EQ(b.reference->id, a->reference->id);
    EXPECT_EQ(b.first_frame_id, a->first_frame_id);
    EXPECT_EQ(b.label(), a->label());
    expect_same_matrix(b.descriptor, a->descriptor);
    ASSERT_EQ(b.observations().size(), a->observations().size());
    for (const auto& [id, obs] : a->observations()) EXPECT_EQ(b.index_in(id), obs.index);
  }
  ASSERT_EQ(loaded.origins.size(), map_->origins.size());
  EXPECT_EQ(loaded.origins.front()->id, map_->origins.front()->id);
  EXPECT_EQ(loaded.database().size(), map_->database().size());
  // New ids do not collide with the loaded ones.
  EXPECT_GT(loaded.new_keyframe_id(), loaded.max_keyframe_id());
  std::uint64_t max_point = 0;
  for (const MapPointPtr& p : loaded.points()) max_point = std::max(max_point, p->id);
  EXPECT_GT(loaded.new_point_id(), max_point);
  std::printf("map file: %zu keyframes, %zu points, %.1f KiB; load %.1f ms\n", loaded.num_keyframes(),
              loaded.num_points(), static_cast<double>(saved.bytes) / 1024.0, info.load_ms);
  fs::remove_all(dir);
}

// Files of older format versions still load, without what they lack (version 1:
// labels; versions 1 and 2: breathing motions); save_map writes them for older
// builds and refuses content they cannot hold.
TEST_F(MapFileTest, OlderVersionsLoadWithoutWhatTheyLack) {
  const fs::path dir = temp_dir("older");
  const std::string labelled_v1 = (dir / "labelled_v1.msmap").string();
  try {
    save_map(labelled_v1, *map_, SensorMode::kRgbd, testing::test_vocabulary(), 1);
    ADD_FAILURE() << "labels saved in version 1";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(contains(e.what(), "class labels") && contains(e.what(), "format version 1")) << e.what();
  }
  EXPECT_FALSE(fs::exists(labelled_v1));
  EXPECT_THROW(save_map(labelled_v1, *map_, SensorMode::kRgbd, testing::test_vocabulary(), kMapFileVersion + 1),
               std::invalid_argument);

  std::map<std::uint64_t, std::vector<std::uint16_t>> labels;
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    for (const KeyFramePtr& k : map_->keyframes()) labels[k->id].swap(k->features.labels);
  }
  const std::string v1 = (dir / "v1.msmap").string();
  save_map(v1, *map_, SensorMode::kRgbd, testing::test_vocabulary(), 1);
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    for (const KeyFramePtr& k : map_->keyframes()) labels[k->id].swap(k->features.labels);
  }
  const std::string v2 = (dir / "v2.msmap").string();
  save_map(v2, *map_, SensorMode::kRgbd, testing::test_vocabulary(), 2);
  EXPECT_EQ(read_map_header(v1).version, 1u);
  EXPECT_EQ(read_map_header(v2).version, 2u);
  for (const std::string& path : {v1, v2}) {
    Map loaded;
    const LoadedMap info = load_map(path, loaded, testing::test_vocabulary());
    std::lock_guard<std::mutex> lock(loaded.mutex());
    EXPECT_EQ(loaded.num_keyframes(), map_->num_keyframes());
    EXPECT_EQ(loaded.num_points(), map_->num_points());
    EXPECT_FALSE(loaded.motion_field());
    for (const MapPointPtr& p : loaded.points()) EXPECT_FALSE(p->motion);
    const bool has_labels = info.header.version >= 2;
    std::size_t labelled = 0;
    for (const KeyFramePtr& k : loaded.keyframes()) labelled += k->features.labels.empty() ? 0 : 1;
    EXPECT_EQ(labelled > 0, has_labels) << path;
    if (!has_labels) {
      for (const MapPointPtr& p : loaded.points()) EXPECT_EQ(p->label(), -1);
    }
  }
  fs::remove_all(dir);
}

// Breathing motions and the motion field come back exactly, and a breathing
// point is where it was at any time; a file of version 2 cannot hold them.
TEST_F(MapFileTest, BreathingMotionsRoundTrip) {
  const fs::path dir = temp_dir("motions");
  const double omega = 2.0 * M_PI * 0.25;
  std::map<std::uint64_t, PointMotionPtr> motions;
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    std::vector<MotionField::Sample> samples;
    int i = 0;
    for (const MapPointPtr& p : map_->points()) {
      if (++i % 3 != 0) continue;
      const Eigen::Vector3d direction = Eigen::Vector3d(0.1 * (i % 5), 0.2, 1.0).normalized();
      p->motion = std::make_shared<const PointMotion>(
          PointMotion::from_sinusoid(omega, direction, 0.001 + 0.0001 * (i % 40), 0.1 * i));
      motions[p->id] = p->motion;
      if (samples.size() < 6) samples.push_back({p->position, p->motion});
    }
    samples.push_back({Eigen::Vector3d(0.01, 0.02, 0.0), nullptr});  // a static sample
    map_->set_motion(std::make_shared<const MotionField>(omega, samples, 4), {}, {});
  }
  const std::string path = (dir / "map.msmap").string();
  const std::string v2 = (dir / "v2.msmap").string();
  EXPECT_EQ(save_map(path, *map_, SensorMode::kRgbd, testing::test_vocabulary()).version, kMapFileVersion);
  try {
    save_map(v2, *map_, SensorMode::kRgbd, testing::test_vocabulary(), 2);
    ADD_FAILURE() << "motions saved in version 2";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(contains(e.what(), "breathing motion") && contains(e.what(), "format version 2")) << e.what();
  }

  // A motion that is not a motion (NaN rate) is refused at load, naming the point.
  std::string nan_message;
  {  // (the point's true motion is kept aside under kNoId)
    std::lock_guard<std::mutex> lock(map_->mutex());
    const MapPointPtr p = map_->points().back();
    PointMotion bad;
    bad.omega = std::nan("");
    std::swap(p->motion, motions[kNoId]);
    p->motion = std::make_shared<const PointMotion>(bad);
  }
  const std::string nan_path = (dir / "nan.msmap").string();
  save_map(nan_path, *map_, SensorMode::kRgbd, testing::test_vocabulary());
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    map_->points().back()->motion = motions[map_->points().back()->id];
    motions.erase(kNoId);
  }
  nan_message = data_error([&] {
    Map m;
    load_map(nan_path, m, testing::test_vocabulary());
  });
  EXPECT_TRUE(contains(nan_message, nan_path) && contains(nan_message, "angular frequency nan") &&
              contains(nan_message, "map point"))
      << nan_message;

  Map loaded;
  load_map(path, loaded, testing::test_vocabulary());
  {
    std::lock_guard<std::mutex> lock_a(map_->mutex());
    std::lock_guard<std::mutex> lock_b(loaded.mutex());
    std::size_t moving = 0;
    for (const MapPointPtr& b : loaded.points()) {
      const auto it = motions.find(b->id);
      if (it == motions.end() || !it->second) {
        EXPECT_FALSE(b->motion) << "point " << b->id;
        continue;
      }
      ++moving;
      ASSERT_TRUE(b->motion) << "point " << b->id;
      EXPECT_EQ(b->motion->omega, it->second->omega);
      EXPECT_EQ(b->motion->sin_part, it->second->sin_part);
      EXPECT_EQ(b->motion->cos_part, it->second->cos_part);
      const MapPointPtr a = [&] {
        for (const MapPointPtr& p : map_->points())
          if (p->id == b->id) return p;
        return MapPointPtr();
      }();
      ASSERT_TRUE(a);
      for (double t : {0.0, 1.7, 12.25}) EXPECT_EQ(b->position_at(t), a->position_at(t));
    }
    EXPECT_GT(moving, 10u);
    const MotionFieldPtr& fa = map_->motion_field();
    const MotionFieldPtr& fb = loaded.motion_field();
    ASSERT_TRUE(fb);
    EXPECT_EQ(fb->omega(), fa->omega());
    EXPECT_EQ(fb->neighbours(), fa->neighbours());
    ASSERT_EQ(fb->samples().size(), fa->samples().size());
    for (std::size_t i = 0; i < fa->samples().size(); ++i) {
      EXPECT_EQ(fb->samples()[i].rest, fa->samples()[i].rest);
      ASSERT_EQ(static_cast<bool>(fb->samples()[i].motion), static_cast<bool>(fa->samples()[i].motion));
      if (fa->samples()[i].motion) {
        EXPECT_EQ(fb->samples()[i].motion->sin_part, fa->samples()[i].motion->sin_part);
      }
    }
    const Eigen::Vector3d X(0.0, 0.0, 0.0);
    const PointMotionPtr ia = fa->interpolate(X), ib = fb->interpolate(X);
    ASSERT_EQ(static_cast<bool>(ia), static_cast<bool>(ib));
    if (ia) {
      EXPECT_EQ(ib->offset(0.8), ia->offset(0.8));
    }
  }
  {  // The shared map goes back to static for the other tests.
    std::lock_guard<std::mutex> lock(map_->mutex());
    for (const MapPointPtr& p : map_->points()) p->motion = nullptr;
    map_->set_motion(nullptr, {}, {});
  }
  fs::remove_all(dir);
}

// A later run: load the map, relocalise a frame from another time in it.
// Two maps of the Atlas not yet merged, each in its own world: version 4 keeps
// which keyframe (and so which point) is in which; older versions refuse them.
TEST(MapFileAtlas, SeveralMapsRoundTripAndOlderVersionsRefuseThem) {
  Map map;
  const testing::LoopPath path;
  const auto camera = testing::test_camera(testing::test_renderer().camera(), 0.08);
  testing::GroundTruthMapper first(map, testing::test_vocabulary());
  testing::GroundTruthMapper second(map, testing::test_vocabulary());
  for (int k = 0; k < 10; ++k) {
    if (k == 5) {
      std::lock_guard<std::mutex> lock(map.mutex());
      map.start_new_map();
    }
    const testing::RenderedView& view = testing::render_on_path(path, 2 * M_PI * k / 32);
    SlamFrame frame = testing::make_frame(static_cast<std::uint64_t>(k), 0.1 * k, view.colour, view.depth, camera);
    Sim3 moved;  // the second map's world: 10 cm and 30 degrees away
    moved.R = Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    moved.t = Eigen::Vector3d(0.1, 0, 0);
    (k < 5 ? first : second).add(std::move(frame), view.depth, view.T_world_camera, k == 5 ? moved : Sim3());
  }
  const fs::path dir = temp_dir("atlas");
  const std::string v4 = (dir / "atlas.msmap").string(), v3 = (dir / "atlas_v3.msmap").string();
  try {
    save_map(v3, map, SensorMode::kRgbd, testing::test_vocabulary(), 3);
    ADD_FAILURE() << "two maps saved in version 3";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(contains(e.what(), "2 maps") && contains(e.what(), "version 4 on")) << e.what();
  }
  EXPECT_FALSE(fs::exists(v3));
  save_map(v4, map, SensorMode::kRgbd, testing::test_vocabulary());
  Map loaded;
  load_map(v4, loaded, testing::test_vocabulary());
  std::lock_guard<std::mutex> lock(map.mutex());
  std::lock_guard<std::mutex> lock_loaded(loaded.mutex());
  EXPECT_EQ(loaded.map_ids(), (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(loaded.num_keyframes_in(0), 5u);
  EXPECT_EQ(loaded.num_keyframes_in(1), 5u);
  EXPECT_EQ(loaded.points_in(1).size(), map.points_in(1).size());
  EXPECT_EQ(loaded.active_map(), 1u);
  for (const KeyFramePtr& k : map.keyframes()) {
    const KeyFramePtr l = loaded.keyframe(k->id);
    ASSERT_TRUE(l);
    EXPECT_EQ(l->map_id, k->map_id);
    EXPECT_TRUE(l->T_cw().isApprox(k->T_cw(), 1e-12));
  }
  for (const MapPointPtr& p : loaded.points()) EXPECT_EQ(p->map_id, p->reference->map_id);
  // A new map after loading takes an id no loaded map has.
  EXPECT_EQ(loaded.start_new_map(), 2u);
  fs::remove_all(dir);
}

TEST_F(MapFileTest, LocalisesInALoadedMap) {
  const fs::path dir = temp_dir("localise");
  const std::string path = (dir / "map.msmap").string();
  save_map(path, *map_, SensorMode::kRgbd, testing::test_vocabulary());
  Map loaded;
  MapLoadExpectations expect;
  expect.mode = SensorMode::kRgbd;
  expect.camera = testing::test_renderer().camera();
  expect.baseline_m = 0.08;
  expect.pyramid_levels = 8;
  expect.pyramid_factor = 1.2;
  const LoadedMap info = load_map(path, loaded, testing::test_vocabulary(), expect);

  const testing::RenderedView& view = testing::render_on_path(testing::LoopPath(), 1.1, 0.003, -6.0);
  BowRelocalizer relocalizer(testing::test_vocabulary());
  SlamFrame in_loaded = testing::make_frame(0, 0.0, view.colour, view.depth, info.camera);
  SlamFrame in_original = testing::make_frame(0, 0.0, view.colour, view.depth, info.camera);
  {
    std::lock_guard<std::mutex> lock(loaded.mutex());
    ASSERT_TRUE(relocalizer.relocalize(in_loaded, loaded));
  }
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    ASSERT_TRUE(relocalizer.relocalize(in_original, *map_));
  }
  // The same answer as in the original map, and the true pose within millimetres.
  EXPECT_LT((in_loaded.T_cw().matrix() - in_original.T_cw().matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((in_loaded.center() - view.T_world_camera.translation()).norm(), 0.002);
  fs::remove_all(dir);
}

TEST_F(MapFileTest, BadFilesGiveClearErrors) {
  const fs::path dir = temp_dir("errors");
  const std::string good = (dir / "good.msmap").string();
  save_map(good, *map_, SensorMode::kRgbd, testing::test_vocabulary());
  const std::string bytes = read_bytes(good);
  const BowVocabulary& vocabulary = testing::test_vocabulary();
  const auto load = [&](const std::string& p, const MapLoadExpectations& e = {}) {
    Map m;
    const std::string message = data_error([&] { load_map(p, m, vocabulary, e); });
    std::lock_guard<std::mutex> lock(m.mutex());
    EXPECT_EQ(m.num_keyframes(), 0u) << "a failed load must leave the map empty";
    return message;
  };

  const std::string missing = (dir / "missing.msmap").string();
  std::string m = load(missing);
  EXPECT_TRUE(contains(m, missing) && contains(m, "cannot open the map file")) << m;

  const std::string foreign = (dir / "notes.txt").string();
  write_bytes(foreign, "timestamp tx ty tz qx qy qz qw\n1 0 0 0 0 0 0 1\n");
  m = load(foreign);
  EXPECT_TRUE(contains(m, foreign) && contains(m, "not an mspipe map file")) << m;

  const std::string truncated = (dir / "truncated.msmap").string();
  write_bytes(truncated, bytes.substr(0, bytes.size() / 2));
  m = load(truncated);
  EXPECT_TRUE(contains(m, "truncated map file") && contains(m, std::to_string(bytes.size()))) << m;

  const std::string flipped = (dir / "flipped.msmap").string();
  std::string corrupt = bytes;
  corrupt[corrupt.size() / 3] = static_cast<char>(corrupt[corrupt.size() / 3] ^ 0x10);
  write_bytes(flipped, corrupt);
  m = load(flipped);
  EXPECT_TRUE(contains(m, "checksum mismatch")) << m;

  const std::string future = (dir / "future.msmap").string();
  std::string other_version = bytes;
  other_version[8] = 99;
  write_bytes(future, other_version);
  m = load(future);
  EXPECT_TRUE(contains(m, "format version 99") && contains(m, "reads versions 1-" + std::to_string(kMapFileVersion)))
      << m;

  // Version 1 had no labels: a labelled keyframe in a file that says version 1 is corrupt.
  const std::string labelled_v1 = (dir / "labelled_v1.msmap").string();
  write_bytes(labelled_v1, with_version(bytes, 1));
  m = load(labelled_v1);
  EXPECT_TRUE(contains(m, labelled_v1) && contains(m, "unknown flags") && contains(m, "format version 1") &&
              contains(m, "keyframe 0 of"))
      << m;

  // A radial-tangential camera without coefficients (found by fuzzing: make_slam_camera's
  // std::invalid_argument escaped the loader). Byte 61: the distortion model, 62: the count.
  ASSERT_EQ(bytes[62], '\0');
  const std::string no_coefficients = (dir / "no_coefficients.msmap").string();
  std::string rt = bytes;
  rt[61] = 1;
  write_bytes(no_coefficients, with_version(rt, static_cast<std::uint8_t>(bytes[8])));
  m = load(no_coefficients);
  EXPECT_TRUE(contains(m, no_coefficients) && contains(m, "radial-tangential distortion needs 4, 5 or 8") &&
              contains(m, "the header has 0") && contains(m, "at byte 66"))
      << m;

  MapLoadExpectations camera;
  CameraModel other = testing::test_renderer().camera();
  other.fx += 10;
  camera.camera = other;
  m = load(good, camera);
  EXPECT_TRUE(contains(m, "saved with camera") && contains(m, "this run's camera")) << m;

  MapLoadExpectations mode;
  mode.mode = SensorMode::kStereo;
  m = load(good, mode);
  EXPECT_TRUE(contains(m, "saved in rgbd mode; this run is stereo")) << m;

  MapLoadExpectations pyramid;
  pyramid.pyramid_levels = 4;
  m = load(good, pyramid);
  EXPECT_TRUE(contains(m, "8-level pyramid")) << m;

  // Another vocabulary turns the descriptors into other words.
  std::vector<cv::Mat> descriptors;
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    for (const KeyFramePtr& k : map_->keyframes()) descriptors.push_back(k->features.descriptors);
  }
  VocabularyTrainingOptions small;
  small.branching = 6;
  small.depth = 3;
  const BowVocabulary other_vocabulary = BowVocabulary::train(descriptors, small);
  {
    Map target;
    m = data_error([&] { load_map(good, target, other_vocabulary); });
    EXPECT_TRUE(contains(m, "saved with another vocabulary")) << m;
  }

  // Loading needs an empty map; saving a non-empty one.
  {
    Map full;
    load_map(good, full, vocabulary);
    EXPECT_THROW(load_map(good, full, vocabulary), std::invalid_argument);
    Map empty;
    EXPECT_THROW(save_map((dir / "empty.msmap").string(), empty, SensorMode::kRgbd, vocabulary), std::invalid_argument);
  }
  const MapFileHeader h = read_map_header(good);
  EXPECT_EQ(h.keyframes, 14u);
  EXPECT_EQ(h.camera.width, 640);
  fs::remove_all(dir);
}

// The whole SLAM: a first run maps half a turn of the loop path and saves its
// map; a second run loads it and its very first frame, from the middle of that
// half turn, is relocalised in it and tracked at the true pose.
TEST(MapFileSystem, ALaterRunLocalisesInTheSavedMap) {
  const fs::path dir = temp_dir("system");
  const std::string path = (dir / "run1.msmap").string();
  const std::string breathing_path = (dir / "run1_breathing.msmap").string();
  auto vocabulary = std::make_shared<const BowVocabulary>(testing::test_vocabulary());
  const testing::LoopPath loop;
  const auto frame_at = [&](double angle, std::uint64_t index) {
    const testing::RenderedView& view = testing::render_on_path(loop, angle);
    Frame f;
    f.index = index;
    f.timestamp = index / 30.0;
    f.image = view.colour;
    f.depth = view.depth;
    f.camera = testing::test_renderer().camera();
    return std::make_pair(f, view.T_world_camera);
  };
  SlamOptions o;
  o.mode = SensorMode::kRgbd;
  o.mapping_thread = false;
  o.loop_closing = false;
  const Eigen::Isometry3d first_camera = frame_at(0.0, 0).second;
  {
    o.relocalization = false;  // the first run maps; the second relocalises in its map
    SlamSystem first(o, vocabulary);
    for (int k = 0; k < 50; ++k) first.process(frame_at(M_PI * k / 50, static_cast<std::uint64_t>(k)).first);
    first.finish();
    ASSERT_GT(first.num_keyframes(), 2u);
    save_map(path, first.map(), SensorMode::kRgbd, *vocabulary);
    {
      std::lock_guard<std::mutex> lock(first.map().mutex());
      for (const MapPointPtr& p : first.map().points())
        p->motion = std::make_shared<const PointMotion>(
            PointMotion::from_sinusoid(1.5, Eigen::Vector3d::UnitZ(), 0.0001, 0.01 * static_cast<double>(p->id)));
    }
    save_map(breathing_path, first.map(), SensorMode::kRgbd, *vocabulary);
  }
  // The same map breathing: a later run keeps its motions only when asked (load_map_motions).
  for (const bool keep : {false, true}) {
    o.relocalization = true;
    SlamSystem later(o, vocabulary);
    const LoadedMap loaded = later.load_map(breathing_path, keep);
    EXPECT_EQ(loaded.breathing_points, loaded.header.points);
    std::lock_guard<std::mutex> lock(later.map().mutex());
    std::size_t moving = 0;
    for (const MapPointPtr& p : later.map().points()) moving += p->motion ? 1 : 0;
    EXPECT_EQ(moving, keep ? later.map().num_points() : 0u) << "keep " << keep;
  }
  o.relocalization = true;
  SlamSystem second(o, vocabulary);
  const LoadedMap info = second.load_map(path);
  EXPECT_GT(info.header.keyframes, 2u);
  int tracked = 0;
  double worst_mm = 0.0;
  for (int k = 0; k < 10; ++k) {
    const auto [f, truth] = frame_at(0.4 * M_PI + 0.01 * k, static_cast<std::uint64_t>(k));
    const FrameResult r = second.process(f);
    if (!r.valid) continue;
    ++tracked;
    // Without kinematics the first run's world is its first camera.
    const Eigen::Isometry3d expected = first_camera.inverse() * truth;
    worst_mm = std::max(worst_mm, 1000 * (r.T_world_camera.translation() - expected.translation()).norm());
  }
  second.finish();
  std::printf("later run in the saved map: %d/10 frames tracked, worst position error %.3f mm, %llu keyframes loaded\n",
              tracked, worst_mm, static_cast<unsigned long long>(info.header.keyframes));
  EXPECT_EQ(tracked, 10);
  EXPECT_LT(worst_mm, 2.0);
  EXPECT_EQ(second.initializations(), 0) << "the loaded map must be used, not a new one";

  // Another sensor mode than the file's is a data error naming the file.
  SlamOptions mono = o;
  mono.mode = SensorMode::kMonocular;
  SlamSystem wrong(mono, vocabulary);
  const std::string message = data_error([&] { wrong.load_map(path); });
  EXPECT_NE(message.find("run1.msmap"), std::string::npos) << message;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mspipe::slam
