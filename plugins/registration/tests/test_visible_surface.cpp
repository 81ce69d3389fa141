#include <gtest/gtest.h>

#include "synthetic_surface.hpp"
#include "visible_surface.hpp"

namespace mspipe::registration {
namespace {

TEST(VisibleSurface, FrontVisibleBackOccluded) {
  // Two parallel planes: the camera above sees the upper one only.
  TriangleMesh mesh = testing::HeightField(1, 20).mesh(2.0);
  for (auto& v : mesh.vertices) v.z() = 0;
  const std::size_t n = mesh.vertices.size(), t = mesh.triangles.size();
  for (std::size_t i = 0; i < n; ++i) mesh.vertices.push_back(mesh.vertices[i] - Eigen::Vector3f(0, 0, 10));
  for (std::size_t i = 0; i < t; ++i) mesh.triangles.push_back(mesh.triangles[i] + Eigen::Vector3i::Constant(int(n)));
  mesh.labels.clear();
  mesh.normals.clear();
  mesh.labels.assign(n, 1);
  mesh.labels.resize(2 * n, 2);
  VisibilityCamera cam;
  // Camera 100 mm above, looking down (z forward = -z of the model).
  cam.T_model_camera.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  cam.T_model_camera.translation() = Eigen::Vector3d(0, 0, 100);
  const TriangleMesh seen = visible_surface(mesh, cam);
  EXPECT_EQ(seen.vertices.size(), n);
  for (auto l : seen.labels) EXPECT_EQ(l, 1);
  EXPECT_EQ(seen.triangles.size(), t);
  EXPECT_TRUE(seen.consistent());
  // Looking away: nothing.
  cam.T_model_camera.linear().setIdentity();
  EXPECT_TRUE(visible_surface(mesh, cam).vertices.empty());
}

}  // namespace
}  // namespace mspipe::registration
