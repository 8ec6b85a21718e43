#include "wiln/registration/error_minimizer.hpp"

#include <tbb/parallel_for.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <string>
#include <type_traits>

namespace wiln::registration {

namespace {

// Sums accumulated per fixed block of reading points, added in block order: the result does not depend on
// how many threads ran (floating-point sums in a thread-dependent order would make runs irreproducible).
constexpr Eigen::Index kBlock = 2048;

template <int D>
struct NormalEquations {
  Eigen::Matrix<double, D, D> A = Eigen::Matrix<double, D, D>::Zero();
  Eigen::Matrix<double, D, 1> b = Eigen::Matrix<double, D, 1>::Zero();
  double sq = 0, abs = 0, w = 0;
  std::size_t pairs = 0;
};

// Σ w g gᵀ with g = [F; r] (D + 1 entries), upper triangle only: A is its top-left block, −b its last column
// above the corner, Σ w r² the corner. One rank-1 update of (D+1)(D+2)/2 products per pair instead of
// separate A, b and error sums.
template <int D>
struct Moments {
  static constexpr int G = D + 1;
  static constexpr int kEntries = G * (G + 1) / 2;
  double m[kEntries] = {};
  double abs = 0, w = 0;
  std::size_t pairs = 0;
  void add(const double* g, double weight) {
    int e = 0;
    for (int r = 0; r < G; ++r) {
      const double wr = weight * g[r];
      for (int c = r; c < G; ++c) m[e++] += wr * g[c];
    }
    abs += weight * std::abs(g[D]);
    w += weight;
    ++pairs;
  }
  void add(const Moments& o) {
    for (int e = 0; e < kEntries; ++e) m[e] += o.m[e];
    abs += o.abs;
    w += o.w;
    pairs += o.pairs;
  }
  NormalEquations<D> equations() const {
    NormalEquations<D> eq;
    int e = 0;
    for (int r = 0; r < G; ++r)
      for (int c = r; c < G; ++c, ++e) {
        if (r < D && c < D) {
          eq.A(r, c) = m[e];
          eq.A(c, r) = m[e];
        } else if (r < D) {
          eq.b(r) = -m[e];  // b = −Σ w r F
        } else {
          eq.sq = m[e];
        }
      }
    eq.abs = abs;
    eq.w = w;
    eq.pairs = pairs;
    return eq;
  }
};

// row_and_residual(p, qi, g) fills g[0..D) with F and g[D] with r; returns false to skip the pair.
template <int D, class RowFn>
NormalEquations<D> accumulate(const MinimizerInput& in, RowFn row_and_residual) {
  const Matches& m = *in.matches;
  const Eigen::Index n = m.reading_size();
  const Eigen::Index blocks = (n + kBlock - 1) / kBlock;
  std::vector<Moments<D>> partial(static_cast<size_t>(blocks));
  const float* weights = in.weights->data();
  tbb::parallel_for(Eigen::Index(0), blocks, [&](Eigen::Index bi) {
    Moments<D> acc;
    const Eigen::Index end = std::min(n, (bi + 1) * kBlock);
    double g[D + 1];
    for (Eigen::Index i = bi * kBlock; i < end; ++i) {
      const int count = m.count[static_cast<size_t>(i)];
      if (count == 0) continue;
      const Eigen::Vector3d p = in.reading->col(i).cast<double>();
      for (int j = 0; j < count; ++j) {
        const size_t s = static_cast<size_t>(i) * m.knn + j;
        const double w = weights[s];
        if (w <= 0) continue;
        if (!row_and_residual(p, m.reference[s], g)) continue;
        acc.add(g, w);
      }
    }
    partial[static_cast<size_t>(bi)] = acc;
  });
  Moments<D> total;
  for (const auto& p : partial) total.add(p);
  return total.equations();
}

template <int D>
bool solve(const Eigen::Matrix<double, D, D>& A, const Eigen::Matrix<double, D, 1>& b, Eigen::Matrix<double, D, 1>& x) {
  Eigen::LDLT<Eigen::Matrix<double, D, D>> ldlt(A);
  const double max_diag = A.diagonal().cwiseAbs().maxCoeff();
  const double min_pivot = ldlt.vectorD().minCoeff();
  if (ldlt.info() == Eigen::Success && ldlt.isPositive() && min_pivot > 1e-12 * max_diag) {
    x = ldlt.solve(b);
  } else {
    // Rank-deficient (e.g. a single plane): the minimum-norm solution moves nothing along unconstrained
    // directions instead of sending them to infinity.
    x = A.completeOrthogonalDecomposition().solve(b);
  }
  return x.allFinite();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace

MinimizerOutput ErrorMinimizer::minimize(const MinimizerInput& in, bool solve_update) const {
  MinimizerOutput out;
  const auto& Q = *in.reference;
  if (options_.type == ErrorMinimizerType::PointToPlane) {
    const auto& N = *in.normals;
    const Eigen::MatrixXf* valid = in.normal_valid;
    // One path for 6-DOF and 4-DOF: D unknowns, the row F of a pair, and the update from the solution x.
    auto point_to_plane = [&](auto dim, auto row, auto update) {
      constexpr int D = decltype(dim)::value;
      const float* Nd = N.data();
      const float* Qd = Q.data();
      const float* Vd = valid ? valid->data() : nullptr;
      const auto eq = accumulate<D>(in, [&](const Eigen::Vector3d& p, std::uint32_t qi, double* g) {
        if (Vd && Vd[qi] <= 0) return false;
        const Eigen::Vector3d n(Nd[3 * qi], Nd[3 * qi + 1], Nd[3 * qi + 2]);
        const Eigen::Vector3d q(Qd[3 * qi], Qd[3 * qi + 1], Qd[3 * qi + 2]);
        g[D] = (p - q).dot(n);
        row(p, n, g);
        return true;
      });
      out.normal_matrix = eq.A;
      out.weighted_squared_error = eq.sq;
      out.weighted_abs_error = eq.abs;
      out.weight_sum = eq.w;
      out.pairs = eq.pairs;
      if (eq.pairs < static_cast<std::size_t>(D)) {
        out.failure = "fewer than " + std::to_string(D) + " pairs with a valid normal";
        return out;
      }
      if (!solve_update) {
        out.ok = true;
        return out;
      }
      Eigen::Matrix<double, D, 1> x;
      if (!solve<D>(eq.A, eq.b, x)) {
        out.failure = "the point-to-plane system has no finite solution";
        return out;
      }
      update(x);
      out.ok = true;
      return out;
    };
    if (!options_.force_4dof)
      return point_to_plane(
          std::integral_constant<int, 6>{},
          [](const Eigen::Vector3d& p, const Eigen::Vector3d& n, double* F) {
            const Eigen::Vector3d c = p.cross(n);
            F[0] = c.x(), F[1] = c.y(), F[2] = c.z();
            F[3] = n.x(), F[4] = n.y(), F[5] = n.z();
          },
          [&](const Eigen::Matrix<double, 6, 1>& x) {
            const Eigen::Vector3d w = x.head<3>();
            const double angle = w.norm();
            out.delta.linear() =
                angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
            out.delta.translation() = x.tail<3>();
          });
    return point_to_plane(
        std::integral_constant<int, 4>{},
        [](const Eigen::Vector3d& p, const Eigen::Vector3d& n, double* F) {
          F[0] = -p.y() * n.x() + p.x() * n.y();  // (ẑ × p)·n
          F[1] = n.x(), F[2] = n.y(), F[3] = n.z();
        },
        [&](const Eigen::Matrix<double, 4, 1>& x) {
          out.delta.linear() = Eigen::AngleAxisd(x(0), Eigen::Vector3d::UnitZ()).toRotationMatrix();
          out.delta.translation() = x.tail<3>();
        });
  }

  // Point-to-point: weighted Kabsch on the pairs; A from the linearization J = [−[p]×, I] for diagnostics.
  const Matches& m = *in.matches;
  Eigen::Vector3d mp = Eigen::Vector3d::Zero(), mq = Eigen::Vector3d::Zero();
  double wsum = 0, sq = 0, ab = 0;
  std::size_t pairs = 0;
  Eigen::Matrix<double, 6, 6> A6 = Eigen::Matrix<double, 6, 6>::Zero();
  for (Eigen::Index i = 0; i < m.reading_size(); ++i)
    for (int j = 0; j < m.count[static_cast<size_t>(i)]; ++j) {
      const size_t s = static_cast<size_t>(i) * m.knn + j;
      const double w = (*in.weights)[s];
      if (w <= 0) continue;
      const Eigen::Vector3d p = in.reading->col(i).cast<double>();
      const Eigen::Vector3d q = Q.col(m.reference[s]).cast<double>();
      mp += w * p;
      mq += w * q;
      wsum += w;
      const double d2 = (p - q).squaredNorm();
      sq += w * d2;
      ab += w * std::sqrt(d2);
      ++pairs;
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>() = -skew(p);
      J.rightCols<3>().setIdentity();
      A6.noalias() += w * J.transpose() * J;
    }
  out.weighted_squared_error = sq;
  out.weighted_abs_error = ab;
  out.weight_sum = wsum;
  out.pairs = pairs;
  if (options_.force_4dof) {
    Eigen::Matrix4d A4;
    const int keep[4] = {2, 3, 4, 5};
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) A4(r, c) = A6(keep[r], keep[c]);
    out.normal_matrix = A4;
  } else {
    out.normal_matrix = A6;
  }
  if (pairs < 3 || !(wsum > 0)) {
    out.failure = "fewer than 3 pairs";
    return out;
  }
  if (!solve_update) {
    out.ok = true;
    return out;
  }
  mp /= wsum;
  mq /= wsum;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < m.reading_size(); ++i)
    for (int j = 0; j < m.count[static_cast<size_t>(i)]; ++j) {
      const size_t s = static_cast<size_t>(i) * m.knn + j;
      const double w = (*in.weights)[s];
      if (w <= 0) continue;
      H.noalias() += w * (in.reading->col(i).cast<double>() - mp) * (Q.col(m.reference[s]).cast<double>() - mq).transpose();
    }
  Eigen::Matrix3d R;
  if (options_.force_4dof) {
    // Yaw-only rotation maximizing Σ w (R p')·q' in the horizontal plane.
    const double yaw = std::atan2(H(0, 1) - H(1, 0), H(0, 0) + H(1, 1));
    R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  } else {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
    R = svd.matrixV() * D * svd.matrixU().transpose();
  }
  out.delta.linear() = R;
  out.delta.translation() = mq - R * mp;
  if (!out.delta.matrix().allFinite()) {
    out.failure = "the point-to-point solution is not finite";
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace wiln::registration
