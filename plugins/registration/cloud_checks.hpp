// Checks that a cloud can constrain a rigid registration, and that a model's
// size is plausible for its stated unit. A registration fed one point, three
// points or a line "succeeds" with a made-up transform (a 3-point cloud fits
// anything with fitness 1), and a liver in millimetres read as metres is
// 200 m long and loses every point to preprocessing.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mspipe/payloads/point_cloud.hpp"

namespace mspipe::registration {

/// Fewest points a registration input may have (RANSAC samples 3, ICP's
/// fitness over fewer means nothing; the preprocessing warns below the same).
constexpr std::size_t kMinRegistrationPoints = 10;

/// Why `cloud` cannot constrain a rigid registration: fewer than
/// kMinRegistrationPoints finite points, all at one place or all on one line
/// (a plane is kept: a partial surface can be nearly flat). nullopt when usable.
std::optional<std::string> registration_degeneracy(const PointCloud& cloud);

/// Diagonal of the bounding box of the finite points (0 when there are none).
double finite_extent(const std::vector<Eigen::Vector3f>& points);
double finite_extent(const PointCloud& cloud);

/// A note when an extent of `extent` in `unit` ("m" or "mm") is implausible
/// for anatomy, instruments or a surgical scene (below 1 mm or above 10 m),
/// naming the unit the file is probably in; empty when plausible.
std::string implausible_extent_note(double extent, const std::string& unit);

}  // namespace mspipe::registration
