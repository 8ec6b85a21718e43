#include "wiln/bag/gnss.hpp"

#include <cmath>

#include "wiln/core/error.hpp"

namespace wiln::bag {
namespace {

TrackErrors errors_of(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  TrackErrors e;
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = (a[i] - b[i]).norm();
    s += d * d;
    e.max = std::max(e.max, d);
  }
  e.rms = std::sqrt(s / static_cast<double>(a.size()));
  e.final = (a.back() - b.back()).norm();
  return e;
}

Eigen::Matrix2d rot(double yaw) {
  Eigen::Matrix2d R;
  R << std::cos(yaw), -std::sin(yaw), std::sin(yaw), std::cos(yaw);
  return R;
}

double length(const std::vector<Eigen::Vector2d>& p) {
  double l = 0;
  for (std::size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

}  // namespace

TrackComparison compare_with_gnss(const prior::TrajectoryBuffer& traj, const std::vector<FixSample>& fixes,
                                  const CompareOptions& opt) {
  TrackComparison c;
  std::vector<Eigen::Vector2d> g, p;
  const FixSample* origin = nullptr;
  double t0 = 0, t1 = 0;
  for (const auto& f : fixes) {
    if (!f.valid() || !traj.covers(f.t)) continue;
    if (!origin) origin = &f, t0 = f.t;
    const Eigen::Vector3d enu =
        enu_of(f.latitude, f.longitude, f.altitude, origin->latitude, origin->longitude, origin->altitude);
    g.emplace_back(enu.x(), enu.y());
    p.push_back(traj.at(f.t).translation().head<2>());
    t1 = f.t;
  }
  if (g.size() < 3)
    throw Error("GNSS comparison: only " + std::to_string(g.size()) +
                " valid fixes fall inside the trajectory's time span (need 3)");
  c.matched = static_cast<int>(g.size());
  c.duration = t1 - t0;
  c.gnss_length = length(g);
  c.prior_length = length(p);

  // fit: Umeyama (rotation + translation) of p onto g.
  Eigen::Vector2d mg = Eigen::Vector2d::Zero(), mp = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < g.size(); ++i) mg += g[i], mp += p[i];
  mg /= static_cast<double>(g.size());
  mp /= static_cast<double>(p.size());
  double sxx = 0, sxy = 0;  // Σ (p−mp)·(g−mg), Σ (p−mp)×(g−mg)
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Eigen::Vector2d a = p[i] - mp, b = g[i] - mg;
    sxx += a.dot(b);
    sxy += a.x() * b.y() - a.y() * b.x();
  }
  c.fit_yaw = std::atan2(sxy, sxx);
  const Eigen::Matrix2d R = rot(c.fit_yaw);
  c.prior_fit.reserve(p.size());
  for (const auto& q : p) c.prior_fit.push_back(R * (q - mp) + mg);
  c.fit = errors_of(c.prior_fit, g);
  c.gnss = g;

  // start: first positions coincide, yaw from the first align_distance metres of GNSS travel.
  std::size_t k = 1;
  double travelled = 0;
  while (k + 1 < g.size() && travelled < opt.align_distance) travelled += (g[k] - g[k - 1]).norm(), ++k;
  const Eigen::Vector2d dg = g[k] - g[0], dp = p[k] - p[0];
  const double yaw = dp.norm() > 1e-6 && dg.norm() > 1e-6 ? std::atan2(dg.y(), dg.x()) - std::atan2(dp.y(), dp.x()) : 0.0;
  const Eigen::Matrix2d Rs = rot(yaw);
  std::vector<Eigen::Vector2d> ps;
  ps.reserve(p.size());
  for (const auto& q : p) ps.push_back(Rs * (q - p[0]) + g[0]);
  c.start = errors_of(ps, g);
  return c;
}

}  // namespace wiln::bag
