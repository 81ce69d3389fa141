#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "model_io.hpp"
#include "mspipe/error.hpp"
#include "synthetic_surface.hpp"

namespace mspipe::registration {
namespace {

namespace fs = std::filesystem;
const fs::path kData = MSPIPE_SHARED_DATA;

TEST(Units, Factors) {
  EXPECT_DOUBLE_EQ(unit_factor("m", "mm"), 1000.0);
  EXPECT_DOUBLE_EQ(unit_factor("mm", "m"), 1e-3);
  EXPECT_THROW(unit_factor("cm", "m"), std::invalid_argument);
  LoadModelOptions o;
  o.file_unit = "inch";
  EXPECT_NE(o.validate(), "");
}

TEST(ModelIo, PlyRoundTripKeepsLabelsAndConvertsUnits) {
  const TriangleMesh mesh = testing::HeightField().mesh(5.0);
  const fs::path file = fs::temp_directory_path() / "mspipe_registration_roundtrip.ply";
  write_mesh_ply(file, mesh);
  LoadModelOptions o;
  o.file_unit = "mm";
  o.output_unit = "m";
  const TriangleMesh back = load_model(file, o);
  ASSERT_EQ(back.vertices.size(), mesh.vertices.size());
  EXPECT_EQ(back.triangles.size(), mesh.triangles.size());
  EXPECT_NEAR(back.vertices[7].x(), mesh.vertices[7].x() * 1e-3, 1e-6);
  EXPECT_EQ(back.unit, "m");
  EXPECT_EQ(back.labels, mesh.labels);
  ASSERT_EQ(back.normals.size(), mesh.normals.size());
  EXPECT_NEAR(back.normals[7].z(), mesh.normals[7].z(), 1e-6);
  fs::remove(file);
}

TEST(ModelIo, TransformFileRoundTripAndRejection) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(1, -2, 30);
  const fs::path file = fs::temp_directory_path() / "mspipe_registration_T.txt";
  { std::ofstream(file) << format_transform(T); }
  EXPECT_TRUE(read_transform_file(file).isApprox(T, 1e-8));
  { std::ofstream(file) << "1 0 0 0\n0 2 0 0\n0 0 1 0\n0 0 0 1\n"; }
  EXPECT_THROW(read_transform_file(file), DataError);
  { std::ofstream(file) << "1 0 0\n"; }
  EXPECT_THROW(read_transform_file(file), DataError);
  fs::remove(file);
}

TEST(ModelIo, MissingFileIsADataError) { EXPECT_THROW(load_model("/nonexistent/model.ply"), DataError); }

TEST(RealData, LoadsObjVtkPcdAndMultiStructureFolder) {
  const fs::path obj = kData / "meshes/liver-smooth.obj", vtk = kData / "meshes/Prostate.vtk",
                 pcd = kData / "clouds/bun0.pcd", folder = kData / "meshes/preop_liver_multi";
  if (!fs::exists(obj) || !fs::exists(vtk) || !fs::exists(pcd) || !fs::exists(folder))
    GTEST_SKIP() << "shared data missing under " << kData;
  const TriangleMesh liver = load_model(obj);
  EXPECT_GT(liver.vertices.size(), 100u);
  EXPECT_GT(liver.triangles.size(), 100u);
  EXPECT_EQ(liver.normals.size(), liver.vertices.size());
  const TriangleMesh prostate = load_model(vtk);
  EXPECT_GT(prostate.triangles.size(), 100u);
  LoadModelOptions m;
  m.file_unit = "m";
  const TriangleMesh bunny = load_model(pcd, m);
  EXPECT_EQ(bunny.vertices.size(), 397u);
  EXPECT_TRUE(bunny.triangles.empty());
  EXPECT_EQ(bunny.normals.size(), 397u);  // the file has normals
  const TriangleMesh multi = load_model(folder);
  EXPECT_TRUE(multi.consistent());
  ASSERT_EQ(multi.label_names.size(), 10u);  // background + 9 structures
  EXPECT_EQ(multi.labels.size(), multi.vertices.size());
  EXPECT_EQ(multi.label_names[6], "liver");
  EXPECT_EQ(multi.labels.front(), 1);
  EXPECT_EQ(multi.labels.back(), 9);
}

}  // namespace
}  // namespace mspipe::registration
