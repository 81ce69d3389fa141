// Reading and writing registration inputs and outputs: pre-operative models
// (meshes or clouds, one file or a folder with one file per structure), 4x4
// transforms as text, and PLY output. Lengths are converted to a stated unit.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/point_cloud.hpp"

namespace mspipe::registration {

/// Metres per unit of a length unit name ("m" or "mm"); nullopt for another name.
std::optional<double> metres_per_unit(const std::string& unit);
/// Factor that converts lengths in `from` to lengths in `to` ("m"/"mm"). Throws std::invalid_argument.
double unit_factor(const std::string& from, const std::string& to);

struct LoadModelOptions {
  std::string file_unit = "mm";    ///< unit of the coordinates in the file(s)
  std::string output_unit = "mm";  ///< unit of the returned model
  std::string frame = "model";
  /// Validation: an error message, or nullopt when the options are usable.
  std::string validate() const;
};

/// Loads a mesh or a cloud: PLY, PCD, OBJ, STL or legacy VTK (a cloud gives a
/// mesh without triangles). A folder loads every such file in it, sorted by
/// name, as one structure each: label i+1 named after the file's stem (label
/// 0 is "background"); a colours.txt beside them ("file, r, g, b" in 0..1)
/// colours the structures. Vertex normals are computed from the triangles
/// when the file has none. Throws mspipe::DataError on unreadable input.
TriangleMesh load_model(const std::filesystem::path& path, const LoadModelOptions& options = {});

/// The mesh's vertices as a cloud (normals, colours and labels carried over).
PointCloud mesh_to_cloud(const TriangleMesh& mesh);
/// The cloud as a mesh without triangles.
TriangleMesh cloud_to_mesh(const PointCloud& cloud);

/// Area-weighted vertex normals of a triangle mesh (unit length; zero for isolated vertices).
void compute_vertex_normals(TriangleMesh& mesh);

/// A 4x4 row-major matrix as text (16 numbers, whitespace or commas). Throws mspipe::DataError.
Eigen::Isometry3d read_transform_file(const std::filesystem::path& path);
std::string format_transform(const Eigen::Isometry3d& T);

/// Writes a cloud (binary PLY with normals, colours and a "label" property when labelled) to `path`.
void write_cloud_ply(const std::filesystem::path& path, const PointCloud& cloud);
/// Writes a mesh as binary PLY (vertices, normals, colours, labels, faces).
void write_mesh_ply(const std::filesystem::path& path, const TriangleMesh& mesh);

}  // namespace mspipe::registration
