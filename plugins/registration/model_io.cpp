// Model and transform IO (see model_io.hpp). The only translation unit that
// includes PCL's VTK-based mesh readers.
#include "model_io.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/io/vtk_lib_io.h>
#include <vtkOutputWindow.h>
#include <vtkSmartPointer.h>

#include "model_file_check.hpp"
#include "mspipe/error.hpp"

namespace mspipe::registration {
namespace {

namespace fs = std::filesystem;

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool supported_extension(const std::string& ext) {
  return ext == ".ply" || ext == ".pcd" || ext == ".obj" || ext == ".stl" || ext == ".vtk";
}

const pcl::PCLPointField* find_field(const pcl::PCLPointCloud2& cloud, const std::string& name) {
  for (const auto& f : cloud.fields)
    if (f.name == name) return &f;
  return nullptr;
}

// The bytes of field `f` of point i (row-major over width x height).
const std::uint8_t* field_at(const pcl::PCLPointCloud2& blob, const pcl::PCLPointField& f, std::size_t i) {
  const std::size_t row = i / blob.width, col = i % blob.width;
  return blob.data.data() + row * blob.row_step + col * blob.point_step + f.offset;
}

// A float field read directly: PCL's own conversion into pcl::Normal (or any
// type with a field the file lacks, such as `curvature`) prints "Failed to
// find match for field" on the console for every file.
std::optional<std::vector<float>> float_field(const pcl::PCLPointCloud2& blob, const std::string& name) {
  const pcl::PCLPointField* f = find_field(blob, name);
  if (!f || (f->datatype != pcl::PCLPointField::FLOAT32 && f->datatype != pcl::PCLPointField::FLOAT64))
    return std::nullopt;
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  std::vector<float> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (f->datatype == pcl::PCLPointField::FLOAT32) {
      std::memcpy(&out[i], field_at(blob, *f, i), sizeof(float));
    } else {
      double v = 0;
      std::memcpy(&v, field_at(blob, *f, i), sizeof(double));
      out[i] = static_cast<float>(v);
    }
  }
  return out;
}

// Vertices (and normals / colours when present) of a PCL blob into `mesh`.
void blob_to_mesh(const pcl::PCLPointCloud2& blob, double scale, TriangleMesh& mesh) {
  const auto x = float_field(blob, "x"), y = float_field(blob, "y"), z = float_field(blob, "z");
  if (!x || !y || !z) return;  // no vertices: reported by the caller
  mesh.vertices.reserve(x->size());
  for (std::size_t i = 0; i < x->size(); ++i)
    mesh.vertices.emplace_back(static_cast<float>((*x)[i] * scale), static_cast<float>((*y)[i] * scale),
                               static_cast<float>((*z)[i] * scale));
  const auto nx = float_field(blob, "normal_x"), ny = float_field(blob, "normal_y"), nz = float_field(blob, "normal_z");
  if (nx && ny && nz)
    for (std::size_t i = 0; i < nx->size(); ++i) mesh.normals.emplace_back((*nx)[i], (*ny)[i], (*nz)[i]);
  // Per-vertex labels (write_mesh_ply's "label" property, or a PCD "label" field).
  if (const pcl::PCLPointField* l = find_field(blob, "label")) {
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const std::uint8_t* b = field_at(blob, *l, i);
      std::uint32_t v = 0;
      switch (l->datatype) {
        case pcl::PCLPointField::UINT8:
        case pcl::PCLPointField::INT8:
          v = *b;
          break;
        case pcl::PCLPointField::UINT16:
        case pcl::PCLPointField::INT16: {
          std::uint16_t u = 0;
          std::memcpy(&u, b, sizeof(u));
          v = u;
          break;
        }
        case pcl::PCLPointField::UINT32:
        case pcl::PCLPointField::INT32:
          std::memcpy(&v, b, sizeof(v));
          break;
        default:
          v = 0;
      }
      mesh.labels.push_back(static_cast<std::uint16_t>(std::min<std::uint32_t>(v, 65535)));
    }
  }
  // Colour packed in 4 bytes (float or uint32 "rgb", uint32 "rgba"): b, g, r, a in memory order.
  const pcl::PCLPointField* c = find_field(blob, "rgb");
  if (!c) c = find_field(blob, "rgba");
  if (c && (c->datatype == pcl::PCLPointField::FLOAT32 || c->datatype == pcl::PCLPointField::UINT32)) {
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      std::uint32_t packed = 0;
      std::memcpy(&packed, field_at(blob, *c, i), sizeof(packed));
      mesh.colours_rgb.push_back({static_cast<std::uint8_t>((packed >> 16) & 0xff),
                                  static_cast<std::uint8_t>((packed >> 8) & 0xff),
                                  static_cast<std::uint8_t>(packed & 0xff)});
    }
  }
}

// VTK's readers report problems (a short read, a bad keyword) through its
// global output window and still return what they got. While a file is read
// the window collects the text instead, and any of it refuses the file. One
// reader at a time: the window is process-wide.
class CollectingOutputWindow : public vtkOutputWindow {
 public:
  // What vtkStandardNewMacro expands to (the macros' trailing semicolons upset -Wpedantic).
  static CollectingOutputWindow* New() {
    auto* window = new CollectingOutputWindow;
    window->InitializeObjectBase();
    return window;
  }
  void DisplayText(const char* text) override { collected += text ? text : ""; }
  std::string collected;
};

std::mutex& vtk_reader_mutex() {
  static std::mutex m;
  return m;
}

class VtkMessages {
 public:
  VtkMessages() : lock_(vtk_reader_mutex()), previous_(vtkOutputWindow::GetInstance()) {
    window_ = vtkSmartPointer<CollectingOutputWindow>::New();
    vtkOutputWindow::SetInstance(window_);
  }
  ~VtkMessages() { vtkOutputWindow::SetInstance(previous_); }
  VtkMessages(const VtkMessages&) = delete;
  VtkMessages& operator=(const VtkMessages&) = delete;
  const std::string& text() const { return window_->collected; }

 private:
  std::lock_guard<std::mutex> lock_;
  vtkSmartPointer<vtkOutputWindow> previous_;
  vtkSmartPointer<CollectingOutputWindow> window_;
};

// The first line of a reader's message, for an error that stays one line.
std::string first_line(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  return printable(line, 200);
}

void check_count(const fs::path& path, const char* what, std::size_t declared, std::size_t read) {
  if (declared != read)
    throw DataError(path.string(), "the file declares " + std::to_string(declared) + " " + what + ", the reader got " +
                                       std::to_string(read) + " (a partial read is refused)");
}

TriangleMesh load_one(const fs::path& path, double scale) {
  const std::string ext = lower_extension(path);
  if (!fs::is_regular_file(path)) throw DataError(path.string(), "no such file");
  if (!supported_extension(ext)) throw DataError(path.string(), "unsupported format (PLY, PCD, OBJ, STL, VTK)");
  // Headers and counts against the bytes present before PCL or VTK see the file (they trust both).
  const ModelFileCounts declared = check_model_file(path);
  TriangleMesh mesh;
  if (ext == ".pcd") {
    pcl::PCLPointCloud2 blob;
    if (pcl::io::loadPCDFile(path.string(), blob) != 0) throw DataError(path.string(), "unreadable PCD file");
    check_count(path, "points", declared.vertices, static_cast<std::size_t>(blob.width) * blob.height);
    blob_to_mesh(blob, scale, mesh);
  } else {
    pcl::PolygonMesh polygons;
    {
      VtkMessages messages;
      // PLY through PCL's own reader, which keeps every vertex property (labels); the rest through VTK.
      bool ok = ext == ".ply" && pcl::io::loadPLYFile(path.string(), polygons) == 0 && !polygons.cloud.data.empty();
      if (!ok) ok = pcl::io::loadPolygonFile(path.string(), polygons) > 0 || !polygons.cloud.data.empty();
      if (!messages.text().empty())
        throw DataError(path.string(), "the reader reported a problem: " + first_line(messages.text()));
      if (!ok) throw DataError(path.string(), "unreadable mesh or cloud");
    }
    // OBJ and STL readers merge or split vertices by design: their counts are not the file's.
    const std::size_t read = static_cast<std::size_t>(polygons.cloud.width) * polygons.cloud.height;
    if (ext == ".ply" || ext == ".vtk") check_count(path, "vertices", declared.vertices, read);
    blob_to_mesh(polygons.cloud, scale, mesh);
    for (const pcl::Vertices& poly : polygons.polygons) {
      // Fan-triangulate polygons with more than three corners.
      for (std::size_t k = 2; k < poly.vertices.size(); ++k)
        mesh.triangles.emplace_back(static_cast<int>(poly.vertices[0]), static_cast<int>(poly.vertices[k - 1]),
                                    static_cast<int>(poly.vertices[k]));
    }
  }
  if (mesh.vertices.empty()) throw DataError(path.string(), "no vertices");
  const auto finite =
      std::count_if(mesh.vertices.begin(), mesh.vertices.end(), [](const Eigen::Vector3f& v) { return v.allFinite(); });
  if (finite == 0)
    throw DataError(path.string(),
                    "no finite vertex (all " + std::to_string(mesh.vertices.size()) + " are NaN or infinite)");
  if (!mesh.consistent()) throw DataError(path.string(), "inconsistent mesh (face index out of range)");
  if (mesh.normals.empty() && !mesh.triangles.empty()) compute_vertex_normals(mesh);
  return mesh;
}

// colours.txt: "file, r, g, b" with components in 0..1.
std::map<std::string, std::array<std::uint8_t, 3>> read_colours(const fs::path& file) {
  std::map<std::string, std::array<std::uint8_t, 3>> colours;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    std::string name;
    double r = 0, g = 0, b = 0;
    if (!(ss >> name >> r >> g >> b)) continue;
    auto to8 = [](double v) { return static_cast<std::uint8_t>(std::clamp(v, 0.0, 1.0) * 255.0 + 0.5); };
    colours[name] = {to8(r), to8(g), to8(b)};
  }
  return colours;
}

}  // namespace

std::optional<double> metres_per_unit(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "mm") return 1e-3;
  return std::nullopt;
}

double unit_factor(const std::string& from, const std::string& to) {
  const auto f = metres_per_unit(from), t = metres_per_unit(to);
  if (!f || !t) throw std::invalid_argument("unknown length unit '" + (f ? to : from) + "' (m or mm)");
  return *f / *t;
}

std::string LoadModelOptions::validate() const {
  if (!metres_per_unit(file_unit)) return "file_unit must be m or mm, not '" + file_unit + "'";
  if (!metres_per_unit(output_unit)) return "output_unit must be m or mm, not '" + output_unit + "'";
  return {};
}

void compute_vertex_normals(TriangleMesh& mesh) {
  mesh.normals.assign(mesh.vertices.size(), Eigen::Vector3f::Zero());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f n =
        (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (int i = 0; i < 3; ++i) mesh.normals[t[i]] += n;  // |n| = 2 x area: area weighting
  }
  for (auto& n : mesh.normals) {
    const float len = n.norm();
    if (len > 0) n /= len;
  }
}

TriangleMesh load_model(const fs::path& path, const LoadModelOptions& options) {
  if (const auto problem = options.validate(); !problem.empty()) throw std::invalid_argument(problem);
  const double scale = unit_factor(options.file_unit, options.output_unit);
  TriangleMesh model;
  if (fs::is_directory(path)) {
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(path))
      if (entry.is_regular_file() && supported_extension(lower_extension(entry.path()))) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw DataError(path.string(), "folder holds no PLY, PCD, OBJ, STL or VTK file");
    const auto colours = read_colours(path / "colours.txt");
    model.label_names.push_back("background");
    for (std::size_t i = 0; i < files.size(); ++i) {
      TriangleMesh part = load_one(files[i], scale);
      const auto label = static_cast<std::uint16_t>(i + 1);
      model.label_names.push_back(files[i].stem().string());
      const int offset = static_cast<int>(model.vertices.size());
      const auto colour = colours.find(files[i].filename().string());
      const bool normals_ok = part.normals.size() == part.vertices.size();
      for (std::size_t v = 0; v < part.vertices.size(); ++v) {
        model.vertices.push_back(part.vertices[v]);
        model.normals.push_back(normals_ok ? part.normals[v] : Eigen::Vector3f::Zero());
        model.labels.push_back(label);
        if (colour != colours.end())
          model.colours_rgb.push_back(colour->second);
        else if (part.colours_rgb.size() == part.vertices.size())
          model.colours_rgb.push_back(part.colours_rgb[v]);
        else
          model.colours_rgb.push_back({200, 200, 200});
      }
      for (const auto& t : part.triangles) model.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
    }
  } else {
    model = load_one(path, scale);
  }
  model.unit = options.output_unit;
  model.frame = options.frame;
  return model;
}

PointCloud mesh_to_cloud(const TriangleMesh& mesh) {
  auto points = std::make_shared<PointCloud::Cloud>();
  points->resize(mesh.vertices.size());
  const bool normals = mesh.normals.size() == mesh.vertices.size();
  const bool colours = mesh.colours_rgb.size() == mesh.vertices.size();
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    auto& p = (*points)[i];
    p.x = mesh.vertices[i].x();
    p.y = mesh.vertices[i].y();
    p.z = mesh.vertices[i].z();
    if (normals) {
      p.normal_x = mesh.normals[i].x();
      p.normal_y = mesh.normals[i].y();
      p.normal_z = mesh.normals[i].z();
    }
    if (colours) {
      p.r = mesh.colours_rgb[i][0];
      p.g = mesh.colours_rgb[i][1];
      p.b = mesh.colours_rgb[i][2];
    } else {
      p.r = p.g = p.b = 200;
    }
  }
  PointCloud cloud;
  cloud.points = points;
  cloud.labels = mesh.labels;
  cloud.has_normals = normals;
  cloud.frame = mesh.frame;
  cloud.unit = mesh.unit;
  return cloud;
}

TriangleMesh cloud_to_mesh(const PointCloud& cloud) {
  TriangleMesh mesh;
  for (const auto& p : cloud.points->points) {
    mesh.vertices.emplace_back(p.x, p.y, p.z);
    if (cloud.has_normals) mesh.normals.emplace_back(p.normal_x, p.normal_y, p.normal_z);
    mesh.colours_rgb.push_back({p.r, p.g, p.b});
  }
  mesh.labels = cloud.labels;
  mesh.frame = cloud.frame;
  mesh.unit = cloud.unit;
  return mesh;
}

Eigen::Isometry3d read_transform_file(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path.string(), "cannot open the transform file");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::replace(text.begin(), text.end(), ',', ' ');
  std::istringstream ss(text);
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i)
    if (!(ss >> m(i / 4, i % 4))) throw DataError(path.string(), "expected 16 numbers (a 4x4 row-major matrix)");
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || std::abs(R.determinant() - 1) > 1e-3 ||
      m.row(3).head<3>().norm() > 1e-9 || std::abs(m(3, 3) - 1) > 1e-9)
    throw DataError(path.string(), "not a rigid transform (rotation not orthonormal or last row not 0 0 0 1)");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = m;
  return T;
}

std::string format_transform(const Eigen::Isometry3d& T) {
  std::ostringstream ss;
  ss << std::setprecision(10);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) ss << (c ? " " : "") << T.matrix()(r, c);
    ss << '\n';
  }
  return ss.str();
}

namespace {

template <class T>
void put(std::ofstream& out, T value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

void write_ply(const fs::path& path, const std::vector<Eigen::Vector3f>& vertices,
               const std::vector<Eigen::Vector3f>& normals, const std::vector<std::array<std::uint8_t, 3>>& colours,
               const std::vector<std::uint16_t>& labels, const std::vector<Eigen::Vector3i>& triangles) {
  errno = 0;
  std::ofstream out(path, std::ios::binary);
  // With the reason: "write failed" alone does not say the disk is full.
  const auto reason = [] { return std::string(errno ? std::strerror(errno) : "unknown reason"); };
  if (!out) throw std::runtime_error("cannot write " + path.string() + ": " + reason());
  const bool has_n = normals.size() == vertices.size() && !vertices.empty();
  const bool has_c = colours.size() == vertices.size() && !vertices.empty();
  const bool has_l = labels.size() == vertices.size() && !vertices.empty();
  out << "ply\nformat binary_little_endian 1.0\ncomment written by mspipe registration\n";
  out << "element vertex " << vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (has_n) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (has_c) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (has_l) out << "property ushort label\n";
  out << "element face " << triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) put(out, vertices[i][k]);
    if (has_n)
      for (int k = 0; k < 3; ++k) put(out, normals[i][k]);
    if (has_c)
      for (int k = 0; k < 3; ++k) put(out, colours[i][k]);
    if (has_l) put(out, labels[i]);
  }
  for (const auto& t : triangles) {
    put(out, static_cast<std::uint8_t>(3));
    for (int k = 0; k < 3; ++k) put(out, static_cast<std::int32_t>(t[k]));
  }
  out.flush();
  if (!out) throw std::runtime_error("write failed for " + path.string() + ": " + reason());
  out.close();
  if (!out) throw std::runtime_error("write failed for " + path.string() + ": " + reason());
}

}  // namespace

void write_cloud_ply(const fs::path& path, const PointCloud& cloud) {
  const TriangleMesh mesh = cloud_to_mesh(cloud);
  write_ply(path, mesh.vertices, mesh.normals, mesh.colours_rgb, mesh.labels, {});
}

void write_mesh_ply(const fs::path& path, const TriangleMesh& mesh) {
  write_ply(path, mesh.vertices, mesh.normals, mesh.colours_rgb, mesh.labels, mesh.triangles);
}

}  // namespace mspipe::registration
