#include "wiln/mapping/dynamic_filter.hpp"

#include <algorithm>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "wiln/core/error.hpp"

namespace wiln::mapping {

namespace {
constexpr float kPi = 3.14159265358979f;
constexpr float kTwoPi = 6.28318530717959f;
constexpr float kEps = 1e-4f;  // ε of ALGORITHMS.md §4 (the floor of every weight)
// m: slack of the conservative reach tests against float rounding (ranges ≤ a few hundred m: errors ~1e-5 m).
constexpr float kReachMargin = 1e-3f;

inline float wrap_pi(float a) {
  if (a > kPi) return a - kTwoPi;
  if (a < -kPi) return a + kTwoPi;
  return a;
}
}  // namespace

std::optional<float> update_probability_dynamic(float p, const Eigen::Vector3f& m, const Eigen::Vector3f& n,
                                                const Eigen::Vector3f& q, float angle_sq,
                                                const DynamicFilterOptions& o) {
  const float eps_d = static_cast<float>(o.eps_d);
  const float m_range = m.norm(), q_range = q.norm();
  const float delta = (q - m).norm();
  const float d_max = static_cast<float>(o.eps_a) * q_range;
  // Update only when the map point is not beyond the hit (it could be occluded by it).
  if (!(q_range + eps_d + d_max >= m_range)) return std::nullopt;
  const float two_beta = 2.0f * static_cast<float>(o.beam_half_angle);
  const float w_v = kEps + (1.0f - kEps) * (m_range > 0 ? std::fabs(n.dot(m) / m_range) : 1.0f);
  const float w_d1 = kEps + (1.0f - kEps) * (1.0f - std::sqrt(std::max(angle_sq, 0.0f)) / two_beta);
  const float off = delta - eps_d;
  float w_d2 = 1.0f;
  if (delta < eps_d || m_range > q_range)
    w_d2 = kEps;
  else if (d_max > 0 && off < d_max)
    w_d2 = kEps + (1.0f - kEps) * off / d_max;
  float w_p2 = kEps;
  if (delta < eps_d)
    w_p2 = 1.0f;
  else if (d_max > 0 && off < d_max)
    w_p2 = kEps + (1.0f - kEps) * (1.0f - off / d_max);
  const float alpha = static_cast<float>(o.alpha), beta = static_cast<float>(o.beta);
  float pd, ps;
  if (p < static_cast<float>(o.threshold)) {
    const float c2 = w_v * w_d1, c1 = 1.0f - c2;
    pd = c1 * p + c2 * w_d2 * ((1.0f - alpha) * (1.0f - p) + beta * p);
    ps = c1 * (1.0f - p) + c2 * w_p2 * (alpha * (1.0f - p) + (1.0f - beta) * p);
  } else {
    pd = 1.0f - kEps;  // once dynamic, dynamic for good
    ps = kEps;
  }
  return pd / (pd + ps);
}

std::optional<float> update_probability_dynamic_surface(float p, const Eigen::Vector3f& m, const Eigen::Vector3f& n,
                                                        float reach, const Eigen::Vector3f& q, float angle_sq,
                                                        const DynamicFilterOptions& o) {
  const float q_range = q.norm();
  if (!(q_range > 0)) return std::nullopt;
  const Eigen::Vector3f u = q / q_range;
  const float nu = n.dot(u);
  if (std::fabs(nu) > 1e-3f) {
    const float t = n.dot(m) / nu;
    const Eigen::Vector3f crossing = t * u;
    // The beam crosses m's surface next to m: compare the hit with that crossing, along the beam.
    if (t > 0 && (crossing - m).squaredNorm() <= reach * reach)
      return update_probability_dynamic(p, crossing, n, q, angle_sq, o);
  }
  // The beam crosses the surface far from m (grazing incidence) or not at all. If it hit that same surface
  // (the hit lies on m's tangent plane), it saw the surface elsewhere: no evidence about m either way.
  // Otherwise it went past m's surface to something else: ALGORITHMS.md §4 on m itself.
  const float tolerance = static_cast<float>(o.eps_d + o.eps_a * q_range);
  if (std::fabs(n.dot(q - m)) <= tolerance) return std::nullopt;
  return update_probability_dynamic(p, m, n, q, angle_sq, o);
}

// ---- AngularIndex -----------------------------------------------------------------------------------------

void AngularIndex::build(const Eigen::Matrix3Xf& pts, float bin, float eps_a, float eps_d, float window) {
  if (!(bin > 0)) throw Error("AngularIndex: bin must be positive");
  cols_ = std::max(1, static_cast<int>(std::lround(kTwoPi / bin)));
  rows_ = std::max(1, static_cast<int>(std::lround(kPi / bin)));
  bin_theta_ = kTwoPi / static_cast<float>(cols_);
  bin_phi_ = kPi / static_cast<float>(rows_);
  inv_bin_theta_ = 1.0f / bin_theta_;
  inv_bin_phi_ = 1.0f / bin_phi_;
  entries_.clear();
  levels_.clear();
  start_.clear();
  row0_ = 0;
  row_count_ = 0;

  std::vector<Entry> raw;
  raw.reserve(static_cast<std::size_t>(pts.cols()));
  std::vector<std::uint32_t> bin_of;
  bin_of.reserve(static_cast<std::size_t>(pts.cols()));
  int rmin = rows_, rmax = -1;
  for (Eigen::Index i = 0; i < pts.cols(); ++i) {
    const Eigen::Vector3f q = pts.col(i);
    const float r = q.norm();
    if (!(r > 1e-6f) || !std::isfinite(r)) continue;
    const Eigen::Vector2f a = spherical_angles(q);
    raw.push_back(Entry{a.x(), a.y(), r, q});
    const int row = row_of(a.x());
    rmin = std::min(rmin, row);
    rmax = std::max(rmax, row);
  }
  if (raw.empty()) return;
  row0_ = rmin;
  row_count_ = rmax - rmin + 1;
  const std::size_t bins = static_cast<std::size_t>(row_count_) * static_cast<std::size_t>(cols_);
  start_.assign(bins + 1, 0);
  for (const Entry& e : raw) {
    const std::size_t b = static_cast<std::size_t>(row_of(e.phi) - row0_) * static_cast<std::size_t>(cols_) +
                          static_cast<std::size_t>(col_of(e.theta));
    bin_of.push_back(static_cast<std::uint32_t>(b));
    ++start_[b + 1];
  }
  for (std::size_t b = 0; b < bins; ++b) start_[b + 1] += start_[b];
  entries_.resize(raw.size());
  {
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < raw.size(); ++i) entries_[fill[bin_of[i]]++] = raw[i];
  }
  phis_.resize(entries_.size());
  thetas_.resize(entries_.size());
  reaches_.resize(entries_.size());
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    phis_[i] = entries_[i].phi;
    thetas_[i] = entries_[i].theta;
    reaches_[i] = entries_[i].range * (1.0f + eps_a) + eps_d;
  }
  row_empty_.assign(static_cast<std::size_t>(row_count_), 1);
  for (int r = 0; r < row_count_; ++r)
    row_empty_[static_cast<std::size_t>(r)] =
        start_[static_cast<std::size_t>(r + 1) * static_cast<std::size_t>(cols_)] ==
        start_[static_cast<std::size_t>(r) * static_cast<std::size_t>(cols_)];

  // Max-reach pyramid.
  Level base;
  base.rows = row_count_;
  base.cols = cols_;
  base.reach.assign(bins, -1.0f);
  for (std::size_t b = 0; b < bins; ++b)
    for (std::uint32_t i = start_[b]; i < start_[b + 1]; ++i)
      base.reach[b] = std::max(base.reach[b], reaches_[i]);
  // Dilated reach (separable max filter): a bin's value covers every bin a nearest search from it may visit.
  // A window of W rad reaches bins whose index differs by up to ceil(W / bin) (+1 for the query's offset
  // within its own bin).
  dilation_ = static_cast<int>(std::ceil(window / std::min(bin_phi_, bin_theta_))) + 1;
  {
    // Columns first (rows without points stay −1 and are skipped), on a copy of each row padded by D bins on
    // both sides with its wrapped neighbours; then rows.
    const int R = row_count_, C = cols_, D = std::min(dilation_, cols_);
    std::vector<float> tmp(bins, -1.0f);
    std::vector<float> padded(static_cast<std::size_t>(C + 2 * D));
    for (int r = 0; r < R; ++r) {
      if (row_empty_[static_cast<std::size_t>(r)]) continue;
      const float* src = &base.reach[static_cast<std::size_t>(r) * static_cast<std::size_t>(C)];
      float* dst = &tmp[static_cast<std::size_t>(r) * static_cast<std::size_t>(C)];
      for (int c = 0; c < C + 2 * D; ++c) padded[static_cast<std::size_t>(c)] = src[((c - D) % C + C) % C];
      for (int c = 0; c < C; ++c) {
        const float* w = &padded[static_cast<std::size_t>(c)];
        float m = -1.0f;
        for (int k = 0; k <= 2 * D; ++k) m = std::max(m, w[k]);
        dst[c] = m;
      }
    }
    dilated_.assign(bins, -1.0f);
    for (int k = 0; k < R; ++k) {
      if (row_empty_[static_cast<std::size_t>(k)]) continue;
      const float* src = &tmp[static_cast<std::size_t>(k) * static_cast<std::size_t>(C)];
      for (int r = std::max(0, k - dilation_); r <= std::min(R - 1, k + dilation_); ++r) {
        float* dst = &dilated_[static_cast<std::size_t>(r) * static_cast<std::size_t>(C)];
        for (int c = 0; c < C; ++c) dst[c] = std::max(dst[c], src[c]);
      }
    }
  }
  levels_.push_back(std::move(base));
  while (levels_.back().rows > 1 || levels_.back().cols > 1) {
    const Level& f = levels_.back();
    Level c;
    c.rows = (f.rows + 1) / 2;
    c.cols = (f.cols + 1) / 2;
    c.reach.assign(static_cast<std::size_t>(c.rows) * static_cast<std::size_t>(c.cols), -1.0f);
    for (int r = 0; r < f.rows; ++r)
      for (int k = 0; k < f.cols; ++k) {
        float& dst = c.reach[static_cast<std::size_t>(r / 2) * static_cast<std::size_t>(c.cols) + static_cast<std::size_t>(k / 2)];
        dst = std::max(dst, f.reach[static_cast<std::size_t>(r) * static_cast<std::size_t>(f.cols) + static_cast<std::size_t>(k)]);
      }
    levels_.push_back(std::move(c));
  }
}

int AngularIndex::nearest(float phi, float theta, float max_sq, float& sq) const {
  if (entries_.empty()) return -1;
  float best = max_sq;
  int found = -1;
  const int cr = row_of(phi), cc = col_of(theta);
  // θ's offset from the centre of its column (in [−bin/2, bin/2] up to rounding): column gaps then need no wrap.
  const float off = wrap_pi(theta - (-kPi + (static_cast<float>(cc) + 0.5f) * bin_theta_));
  const float* P = phis_.data();
  const float* Q = thetas_.data();
  auto row_gap = [&](int r) {
    const float lo = -0.5f * kPi + static_cast<float>(r) * bin_phi_, hi = lo + bin_phi_;
    return phi < lo ? lo - phi : (phi > hi ? phi - hi : 0.0f);
  };
  auto scan_bin = [&](const std::uint32_t* row_start, int c) {
    const std::uint32_t e = row_start[c + 1];
    for (std::uint32_t i = row_start[c]; i < e; ++i) {
      const float dp = phi - P[i];
      float dt = theta - Q[i];
      if (dt > kPi) dt -= kTwoPi;
      if (dt < -kPi) dt += kTwoPi;
      const float d = dp * dp + dt * dt;
      if (d <= best) {
        // Ties: the lowest entry index, so that the result does not depend on visiting order.
        if (d < best || found < 0 || static_cast<int>(i) < found) found = static_cast<int>(i);
        best = d;
      }
    }
  };
  // Visits row r; returns false when no row farther in direction `dir` can hold anything closer than `best`.
  auto visit_row = [&](int r, int dir) {
    const float gp = row_gap(r);
    const float gp2 = gp * gp;
    if (gp2 > best) return false;
    if (r < row0_) return dir > 0;  // below the rows holding points: only rows above can
    if (r >= row0_ + row_count_) return dir < 0;
    if (row_empty_[static_cast<std::size_t>(r - row0_)]) return true;  // lidar rings leave most rows empty
    const std::uint32_t* row_start = &start_[static_cast<std::size_t>(r - row0_) * static_cast<std::size_t>(cols_)];
    scan_bin(row_start, cc);
    const int half = cols_ / 2;
    for (int dc = 1; dc <= half; ++dc) {
      const float base = (static_cast<float>(dc) - 0.5f) * bin_theta_;
      const float g1 = std::max(0.0f, base - off), g2 = std::max(0.0f, base + off);
      const bool a1 = gp2 + g1 * g1 <= best, a2 = gp2 + g2 * g2 <= best;
      if (!a1 && !a2) break;  // column gaps only grow from here on
      if (a1) scan_bin(row_start, cc + dc >= cols_ ? cc + dc - cols_ : cc + dc);
      if (a2 && 2 * dc != cols_) scan_bin(row_start, cc - dc < 0 ? cc - dc + cols_ : cc - dc);
    }
    return true;
  };
  visit_row(cr, 0);
  bool down = true, up = true;
  for (int dr = 1; (down || up) && dr <= rows_; ++dr) {
    if (down) down = visit_row(cr - dr, -1);
    if (up) up = visit_row(cr + dr, +1);
  }
  if (found >= 0) sq = best;
  return found;
}

float AngularIndex::max_reach(float phi0, float phi1, float theta0, float theta1) const {
  if (entries_.empty()) return -1.0f;
  int r0 = row_of(phi0) - row0_, r1 = row_of(phi1) - row0_;
  r0 = std::max(r0, 0);
  r1 = std::min(r1, row_count_ - 1);
  if (r0 > r1) return -1.0f;
  // Column segments (at most two, split at the wrap).
  int segs[2][2];
  int nseg = 0;
  if (theta1 - theta0 >= kTwoPi - bin_theta_) {
    segs[0][0] = 0;
    segs[0][1] = cols_ - 1;
    nseg = 1;
  } else {
    const int c0 = col_of(theta0), c1 = col_of(theta1);
    if (c0 <= c1) {
      segs[0][0] = c0;
      segs[0][1] = c1;
      nseg = 1;
    } else {
      segs[0][0] = c0;
      segs[0][1] = cols_ - 1;
      segs[1][0] = 0;
      segs[1][1] = c1;
      nseg = 2;
    }
  }
  int span = r1 - r0 + 1;
  for (int s = 0; s < nseg; ++s) span = std::max(span, segs[s][1] - segs[s][0] + 1);
  // The level at which the window spans ≤ 4 coarse bins per axis.
  std::size_t level = 0;
  while (level + 1 < levels_.size() && (span >> level) > 4) ++level;
  const Level& L = levels_[level];
  float best = -1.0f;
  for (int r = r0 >> level; r <= (r1 >> level); ++r)
    for (int s = 0; s < nseg; ++s)
      for (int c = segs[s][0] >> level; c <= (segs[s][1] >> level); ++c)
        best = std::max(best, L.reach[static_cast<std::size_t>(r) * static_cast<std::size_t>(L.cols) + static_cast<std::size_t>(c)]);
  return best;
}

// ---- DynamicPointFilter -------------------------------------------------------------------------------------

DynamicPointFilter::DynamicPointFilter(const DynamicFilterOptions& options, double sensor_range, double rho,
                                       double normal_max_distance)
    : o_(options),
      range_(sensor_range),
      rho_(static_cast<float>(rho)),
      max_neighbour_(static_cast<float>(normal_max_distance)) {}

std::optional<float> DynamicPointFilter::update_point(const MapPoint& mp, const Eigen::Vector3f& m,
                                                     const Eigen::Matrix3f& Rt, const Eigen::Vector3f& q,
                                                     float angle_sq) const {
  // A surface: a valid normal of a point that is not isolated. An isolated point (a snowflake, whose "normal"
  // comes from other flakes a metre away) has no known surface: ALGORITHMS.md §4 on the point, viewed as facing
  // the beam (its observation direction stands for the normal: w_v ≈ 1).
  if (o_.surface_aware && mp.normal_valid && !mp.isolated)
    return update_probability_dynamic_surface(mp.probability_dynamic, m, Rt * mp.normal,
                                              2.0f * std::max(rho_, mp.knn_radius), q, angle_sq, o_);
  const Eigen::Vector3f n = Rt * (o_.surface_aware && mp.isolated ? mp.observation : mp.normal);
  return update_probability_dynamic(mp.probability_dynamic, m, n, q, angle_sq, o_);
}

DynamicFilterStats DynamicPointFilter::apply(LocalMap& map, const Eigen::Matrix3Xf& scan, const Isometry3& T,
                                             std::vector<Eigen::Vector3f>& removed) {
  DynamicFilterStats st;
  const float two_beta = 2.0f * static_cast<float>(o_.beam_half_angle);
  const float max_sq = two_beta * two_beta;
  index_.build(scan, static_cast<float>(o_.beam_half_angle) * 0.5f, static_cast<float>(o_.eps_a),
               static_cast<float>(o_.eps_d), two_beta);
  if (index_.empty()) return st;
  const Eigen::Matrix3f Rt = T.linear().transpose().cast<float>();
  const Eigen::Vector3d td = T.translation();
  const Eigen::Vector3f t = td.cast<float>();
  const float range = static_cast<float>(range_);
  const float threshold = static_cast<float>(o_.threshold);

  // The blocks within the sensor range.
  std::vector<Block*> blocks;
  map.for_each_cell([&](Cell& cell) {
    if (map.cell_box(cell.key).exteriorDistance(td) >= range_) return;
    for (const std::uint32_t bi : cell.occupied) {
      Block* b = cell.blocks[bi].get();
      if (b->indexed > 0 && b->box.exteriorDistance(t) < range) blocks.push_back(b);
    }
  });
  st.blocks_in_range = static_cast<std::int64_t>(blocks.size());

  struct Result {
    bool culled = false, changed = false;
    std::int64_t in_range = 0, updated = 0, surface = 0, occluded = 0, searched = 0, no_beam = 0, short_beam = 0;
    std::vector<Eigen::Vector3f> removed;
  };
  std::vector<Result> results(blocks.size());
  // Blocks in parallel: each writes the probabilities and flags of its own points only.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks.size(), 8), [&](const tbb::blocked_range<std::size_t>& rg) {
    for (std::size_t k = rg.begin(); k != rg.end(); ++k) {
      Block& b = *blocks[k];
      Result& res = results[k];
      // Culling on the block's bounding sphere in the sensor frame: no beam within 2β_h of it, or every such
      // beam stops in front of it (a surface point is compared through its tangent-plane crossing, up to
      // 2·max(ρ, r_k) nearer).
      const Eigen::Vector3f c = Rt * (b.box.center() - t);
      const float rb = 0.5f * b.box.diagonal().norm() + 1e-3f;
      const float dc = c.norm();
      if (dc > rb) {
        const float dxy = std::sqrt(c.x() * c.x() + c.y() * c.y());
        const Eigen::Vector2f ac = spherical_angles(c);
        const float ang = std::asin(std::min(1.0f, rb / dc));
        float th0 = -kPi, th1 = kPi + kTwoPi;  // full circle
        if (dxy > rb) {
          const float az = std::asin(std::min(1.0f, rb / dxy)) + two_beta;
          th0 = ac.y() - az;
          th1 = ac.y() + az;
        }
        const float reach = index_.max_reach(ac.x() - ang - two_beta, ac.x() + ang + two_beta, th0, th1);
        const float slack = o_.surface_aware ? 2.0f * std::max(rho_, b.max_knn_radius) : 0.0f;
        if (reach < 0 || reach < dc - rb - slack - (kReachMargin + kReachMargin * 0.01f * dc)) {
          res.culled = true;
          continue;
        }
      }
      for (std::uint32_t i = 0; i < b.indexed; ++i) {
        MapPoint& mp = b.points[i];
        const Eigen::Vector3f m = Rt * (mp.position - t);
        const float d2 = m.squaredNorm();
        if (d2 >= range * range) continue;
        ++res.in_range;
        const Eigen::Vector2f a = spherical_angles(m);
        // No beam near, or every beam near stops in front of it: no update (one lookup, exact). The update
        // needs reach(q) ≥ ‖m‖ (‖crossing‖ ≥ ‖m‖ − slack for a surface point); `margin` covers float rounding
        // between this test and the update's own.
        const bool surface = o_.surface_aware && mp.normal_valid && !mp.isolated;
        const float slack = surface ? 2.0f * std::max(rho_, mp.knn_radius) : 0.0f;
        const float m_range = std::sqrt(d2);
        const float needed = m_range - slack - (kReachMargin + kReachMargin * 0.01f * m_range);
        if (index_.reach_near(a.x(), a.y()) < needed) {
          ++res.occluded;
          continue;
        }
        ++res.searched;
        float sq = 0;
        const int j = index_.nearest(a.x(), a.y(), max_sq, sq);
        if (j < 0) {
          ++res.no_beam;
          continue;
        }
        // The nearest beam stops in front of it: no update, without evaluating the rule.
        if (index_.reach(j) < needed) {
          ++res.short_beam;
          continue;
        }
        const auto p = update_point(mp, m, Rt, index_.entry(j).point, sq);
        if (!p) continue;
        ++res.updated;
        res.surface += surface;
        res.changed = true;
        mp.probability_dynamic = *p;
        if (*p > threshold) {
          mp.flags |= MapPoint::kRemoved;
          res.removed.push_back(mp.position);
        }
      }
    }
  });
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    Result& res = results[k];
    st.blocks_culled += res.culled;
    st.points_in_range += res.in_range;
    st.points_occluded += res.occluded;
    st.points_searched += res.searched;
    st.points_no_beam += res.no_beam;
    st.points_short_beam += res.short_beam;
    st.points_updated += res.updated;
    st.surface_updates += res.surface;
    st.points_removed += static_cast<std::int64_t>(res.removed.size());
    if (!res.removed.empty()) {
      map.mark_modified(*blocks[k]);  // bumps the cell's version too
      removed.insert(removed.end(), res.removed.begin(), res.removed.end());
    } else if (res.changed) {
      ++blocks[k]->cell->version;
    }
  }
  return st;
}

}  // namespace wiln::mapping
