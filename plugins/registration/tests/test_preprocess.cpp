#include <gtest/gtest.h>

#include "model_io.hpp"
#include "preprocess.hpp"
#include "synthetic_surface.hpp"

namespace mspipe::registration {
namespace {

TEST(Preprocess, VoxelGridKeepsMajorityLabelsAndOrientsNormals) {
  const PointCloud cloud = mesh_to_cloud(testing::HeightField().mesh(0.5));
  PreprocessOptions o;
  o.voxel_size = 2.0;
  o.viewpoint = Eigen::Vector3d(0, 0, 500);
  const PreprocessResult r = preprocess(cloud, o);
  EXPECT_EQ(r.input_points, cloud.points->size());
  EXPECT_LT(r.after_voxel, r.input_points / 10);
  EXPECT_GT(r.after_voxel, r.input_points / 25);
  ASSERT_EQ(r.cloud.labels.size(), r.cloud.points->size());
  EXPECT_TRUE(r.cloud.has_normals);
  std::size_t facing = 0;
  for (std::size_t i = 0; i < r.cloud.points->size(); ++i) {
    const auto& p = (*r.cloud.points)[i];
    const Eigen::Vector3f to_view = Eigen::Vector3f(0, 0, 500) - p.getVector3fMap();
    if (p.getNormalVector3fMap().dot(to_view) > 0) ++facing;
    EXPECT_EQ(r.cloud.labels[i], p.x < 0 ? 1 : 2) << "voxel straddling x=0 may vote either way";
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_EQ(facing, r.cloud.points->size());
}

TEST(Preprocess, StatisticalOutlierRemovalDropsFarPoints) {
  PointCloud cloud = mesh_to_cloud(testing::HeightField().mesh(1.0));
  auto points = std::make_shared<PointCloud::Cloud>(*cloud.points);
  for (int i = 0; i < 20; ++i) {
    PointCloud::Point p;
    p.x = static_cast<float>(i * 7 - 60);
    p.y = 30.0f;
    p.z = 200.0f + static_cast<float>(i * 13);
    points->push_back(p);
    cloud.labels.push_back(1);
  }
  cloud.points = points;
  const PointCloud kept = remove_statistical_outliers(cloud, 20, 2.0);
  EXPECT_LE(kept.points->size(), cloud.points->size() - 20);
  EXPECT_EQ(kept.labels.size(), kept.points->size());
  for (const auto& p : kept.points->points) EXPECT_LT(p.z, 150.0f);
}

TEST(Preprocess, OptionsValidation) {
  PreprocessOptions o;
  EXPECT_NE(o.validate(), "");  // normals without any radius
  o.voxel_size = 1;
  EXPECT_EQ(o.validate(), "");
  o.outlier_neighbours = -1;
  EXPECT_NE(o.validate(), "");
}

}  // namespace
}  // namespace mspipe::registration
