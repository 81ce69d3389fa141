// PoseGraph of bundle_adjustment.hpp: SE(3) / Sim(3) pose-graph optimisation.
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <ceres/ceres.h>

#include "geometry/bundle_adjustment.hpp"
#include "geometry/ceres_pose.hpp"

namespace mspipe::slam {

namespace {

/// Residual of one relative measurement S_i_j between vertices S_i_w and
/// S_j_w (each a pose block and a log-scale block): the error transform
/// E = S_i_j^-1 * S_i_w * S_j_w^-1 as (2 vec(q_E), t_E, log s_E), zero when
/// the vertices agree with the measurement. Near the optimum the first part
/// is the rotation vector of E.
class RelativeSim3Cost {
 public:
  RelativeSim3Cost(const Sim3& S_i_j, double weight)
      : q_m_inv_(Eigen::Quaterniond(S_i_j.R).normalized().conjugate()),
        t_m_(S_i_j.t),
        log_s_m_(std::log(S_i_j.s)),
        inv_s_m_(1.0 / S_i_j.s),
        sqrt_weight_(std::sqrt(weight)) {}

  template <typename T>
  bool operator()(const T* pose_i, const T* log_s_i, const T* pose_j, const T* log_s_j, T* r) const {
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Eigen::Quaternion<T>> q_i(pose_i), q_j(pose_j);
    const Eigen::Map<const Vec3> t_i(pose_i + 4), t_j(pose_j + 4);
    // S_i_w * S_j_w^-1 = (s_i / s_j, R_i R_j^T, t_i - (s_i / s_j) R_i R_j^T t_j)
    const T s_ij = exp(log_s_i[0] - log_s_j[0]);
    const Eigen::Quaternion<T> q_ij = q_i * q_j.conjugate();
    const Vec3 t_ij = t_i - s_ij * (q_ij * t_j);
    // S_i_j^-1 * (that) = (s_ij / s_m, R_m^T R_ij, R_m^T (t_ij - t_m) / s_m)
    const Eigen::Quaternion<T> q_m_inv = q_m_inv_.cast<T>();
    Eigen::Quaternion<T> q_e = q_m_inv * q_ij;
    if (q_e.w() < T(0)) q_e.coeffs() *= T(-1);  // q and -q are the same rotation: take the short way
    const Vec3 t_e = (q_m_inv * (t_ij - t_m_.cast<T>())) * T(inv_s_m_);
    const T w(sqrt_weight_);
    r[0] = w * T(2) * q_e.x();
    r[1] = w * T(2) * q_e.y();
    r[2] = w * T(2) * q_e.z();
    r[3] = w * t_e.x();
    r[4] = w * t_e.y();
    r[5] = w * t_e.z();
    r[6] = w * (log_s_i[0] - log_s_j[0] - T(log_s_m_));
    return true;
  }

 private:
  Eigen::Quaterniond q_m_inv_;
  Eigen::Vector3d t_m_;
  double log_s_m_, inv_s_m_, sqrt_weight_;
};

void check_sim3(const Sim3& S, const std::string& where) {
  if (!(S.s > 0) || !std::isfinite(S.s))
    throw std::invalid_argument(where + ": scale " + std::to_string(S.s) + " must be > 0 and finite");
  if (!S.R.allFinite() || !S.t.allFinite()) throw std::invalid_argument(where + ": transform is not finite");
  const double orthogonality = (S.R.transpose() * S.R - Eigen::Matrix3d::Identity()).norm();
  if (!(orthogonality < 1e-6))
    throw std::invalid_argument(where +
                                ": rotation is not orthonormal (|R^T R - I| = " + std::to_string(orthogonality) + ")");
}

}  // namespace

std::string PoseGraphOptions::validate() const {
  std::ostringstream m;
  if (max_iterations < 1)
    m << "max_iterations = " << max_iterations << " must be >= 1";
  else if (num_threads < 1)
    m << "num_threads = " << num_threads << " must be >= 1";
  return m.str();
}

int PoseGraph::add_vertex(const Sim3& S_camera_world, bool fixed) {
  check_sim3(S_camera_world, "PoseGraph::add_vertex " + std::to_string(vertices_.size()));
  Vertex v{};
  detail::pose_to_block(S_camera_world.R, S_camera_world.t, v.pose);
  v.log_s = std::log(S_camera_world.s);
  v.fixed = fixed;
  vertices_.push_back(v);
  return static_cast<int>(vertices_.size()) - 1;
}

void PoseGraph::add_edge(int i, int j, const Sim3& S_i_j, double weight) {
  const std::string where = "PoseGraph::add_edge(" + std::to_string(i) + ", " + std::to_string(j) + ")";
  const auto known = [this](int k) { return k >= 0 && static_cast<std::size_t>(k) < vertices_.size(); };
  if (!known(i) || !known(j))
    throw std::invalid_argument(where + ": unknown vertex (" + std::to_string(vertices_.size()) + " vertices)");
  if (i == j) throw std::invalid_argument(where + ": an edge needs two different vertices");
  if (!(weight > 0) || !std::isfinite(weight))
    throw std::invalid_argument(where + ": weight " + std::to_string(weight) + " must be > 0");
  check_sim3(S_i_j, where);
  edges_.push_back({i, j, S_i_j, weight});
}

Sim3 PoseGraph::vertex(int index) const {
  const Vertex& v = vertices_.at(static_cast<std::size_t>(index));
  return {std::exp(v.log_s), detail::block_rotation(v.pose).toRotationMatrix(), detail::block_translation(v.pose)};
}

double PoseGraph::optimize(const PoseGraphOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("PoseGraphOptions: " + problem);
  if (edges_.empty()) return 0.0;
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  detail::PoseManifold manifold;
  std::vector<bool> used(vertices_.size(), false);
  for (const Edge& e : edges_) {
    Vertex& vi = vertices_[static_cast<std::size_t>(e.i)];
    Vertex& vj = vertices_[static_cast<std::size_t>(e.j)];
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<RelativeSim3Cost, 7, 7, 1, 7, 1>(new RelativeSim3Cost(e.S_i_j, e.weight)),
        nullptr, vi.pose, &vi.log_s, vj.pose, &vj.log_s);
    used[static_cast<std::size_t>(e.i)] = used[static_cast<std::size_t>(e.j)] = true;
  }
  for (std::size_t k = 0; k < vertices_.size(); ++k) {
    if (!used[k]) continue;
    Vertex& v = vertices_[k];
    problem.SetManifold(v.pose, &manifold);
    if (v.fixed) problem.SetParameterBlockConstant(v.pose);
    if (v.fixed || !options.sim3) problem.SetParameterBlockConstant(&v.log_s);
  }
  ceres::Solver::Options solver_options;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = options.num_threads;
  solver_options.logging_type = ceres::SILENT;
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  } else {
    solver_options.linear_solver_type = ceres::DENSE_QR;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) throw std::runtime_error("PoseGraph::optimize: Ceres failed: " + summary.message);
  return summary.final_cost;
}

}  // namespace mspipe::slam
