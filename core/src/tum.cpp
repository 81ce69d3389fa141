#include "mspipe/io/tum.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "mspipe/artifact.hpp"
#include "mspipe/error.hpp"
#include "mspipe/io/text_lines.hpp"

namespace mspipe {

Trajectory read_tum_trajectory(const std::filesystem::path& file) {
  Trajectory t;
  for_each_data_line(file, [&](const std::string& line, int number) {
    std::istringstream ss(line);
    double v[8];
    int n = 0;
    while (n < 8 && ss >> v[n]) ++n;
    std::string extra;
    if (n < 8 || (ss >> extra && extra[0] != '#'))
      throw DataError(file.string(), number, "expected 8 numbers 'timestamp tx ty tz qx qy qz qw', got '" + line + "'");
    for (double x : v)
      if (!std::isfinite(x)) throw DataError(file.string(), number, "non-finite value");
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > 1e-2)
      throw DataError(file.string(), number, "quaternion norm " + std::to_string(norm) + " is not 1");
    q.normalize();
    StampedPose p;
    p.timestamp = v[0];
    p.T_world_camera.linear() = q.toRotationMatrix();
    p.T_world_camera.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    t.poses.push_back(p);
  });
  std::stable_sort(t.poses.begin(), t.poses.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.timestamp < b.timestamp; });
  return t;
}

std::string format_tum_line(const StampedPose& p, int pose_decimals) {
  const Eigen::Quaterniond q(p.T_world_camera.linear());
  const Eigen::Vector3d t = p.T_world_camera.translation();
  char buf[512];
  if (pose_decimals < 0)
    std::snprintf(buf, sizeof buf, "%.9f %.17g %.17g %.17g %.17g %.17g %.17g %.17g", p.timestamp, t.x(), t.y(), t.z(),
                  q.x(), q.y(), q.z(), q.w());
  else
    std::snprintf(buf, sizeof buf, "%.9f %.*f %.*f %.*f %.*f %.*f %.*f %.*f", p.timestamp, pose_decimals, t.x(),
                  pose_decimals, t.y(), pose_decimals, t.z(), pose_decimals, q.x(), pose_decimals, q.y(), pose_decimals,
                  q.z(), pose_decimals, q.w());
  return buf;
}

void write_tum_rows(const std::filesystem::path& file, const std::vector<TumRow>& rows,
                    const TumWriteOptions& options) {
  AtomicFile f(file);
  f.stream() << options.header << '\n';
  char lost[64];
  for (const TumRow& row : rows) {
    if (row.T_world_camera) {
      f.stream() << format_tum_line({row.timestamp, *row.T_world_camera}, options.pose_decimals) << '\n';
    } else {
      std::snprintf(lost, sizeof lost, "# %.9f lost", row.timestamp);
      f.stream() << lost << '\n';
    }
  }
  f.commit();
}

void write_tum_trajectory(const std::filesystem::path& file, const Trajectory& trajectory) {
  std::vector<TumRow> rows;
  rows.reserve(trajectory.poses.size());
  for (const StampedPose& p : trajectory.poses) rows.push_back({p.timestamp, p.T_world_camera});
  write_tum_rows(file, rows);
}

}  // namespace mspipe
