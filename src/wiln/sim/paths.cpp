#include "wiln/sim/paths.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "wiln/core/error.hpp"
#include "wiln/sim/noise.hpp"
#include "wiln/sim/rng.hpp"

namespace wiln::sim {

const char* path_kind_name(PathKind k) {
  switch (k) {
    case PathKind::SkiTrail: return "ski_trail";
    case PathKind::FootTrail: return "foot_trail";
    case PathKind::Road: return "road";
  }
  return "?";
}

void Path::finalize() {
  s.assign(points.size(), 0.0);
  for (size_t i = 1; i < points.size(); ++i) s[i] = s[i - 1] + (points[i] - points[i - 1]).norm();
}

namespace {
// Index of the segment [i, i+1] holding arc length `arc`.
size_t segment_of(const std::vector<double>& s, double arc) {
  if (s.size() < 2) return 0;
  auto it = std::upper_bound(s.begin(), s.end(), arc);
  size_t i = it == s.begin() ? 0 : static_cast<size_t>(it - s.begin()) - 1;
  return std::min(i, s.size() - 2);
}
double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }
}  // namespace

Eigen::Vector2d Path::at(double arc) const {
  if (points.size() == 1) return points[0];
  const size_t i = segment_of(s, arc);
  const double len = s[i + 1] - s[i];
  const double t = len > 0 ? std::clamp((arc - s[i]) / len, 0.0, 1.0) : 0.0;
  return points[i] + t * (points[i + 1] - points[i]);
}

double Path::heading_at(double arc) const {
  const size_t i = segment_of(s, arc);
  const Eigen::Vector2d d = points[i + 1] - points[i];
  return std::atan2(d.y(), d.x());
}

double Path::width_at(double arc) const {
  const size_t i = segment_of(s, arc);
  const double len = s[i + 1] - s[i];
  const double t = len > 0 ? std::clamp((arc - s[i]) / len, 0.0, 1.0) : 0.0;
  return widths[i] + t * (widths[i + 1] - widths[i]);
}

double Path::curvature_at(double arc, double span) const {
  const double a0 = std::max(0.0, arc - span), a1 = std::min(length(), arc + span);
  if (a1 - a0 < 1e-6) return 0;
  return wrap(heading_at(a1) - heading_at(a0)) / (a1 - a0);
}

Path::Nearest Path::nearest(const Eigen::Vector2d& p, std::optional<std::size_t> hint, std::size_t window) const {
  Nearest best;
  best.distance = std::numeric_limits<double>::infinity();
  if (points.size() < 2) return best;
  size_t lo = 0, hi = points.size() - 1;
  if (hint) {
    lo = *hint > window ? *hint - window : 0;
    hi = std::min(points.size() - 1, *hint + window + 1);
  }
  for (size_t i = lo; i < hi; ++i) {
    const Eigen::Vector2d d = points[i + 1] - points[i];
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - points[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (points[i] + t * d - p).norm();
    if (dist < best.distance) {
      best.distance = dist;
      best.arc = s[i] + t * std::sqrt(len2);
      best.segment = i;
    }
  }
  return best;
}

Path Path::reversed(const std::string& new_name) const {
  Path r;
  r.name = new_name;
  r.points.assign(points.rbegin(), points.rend());
  r.widths.assign(widths.rbegin(), widths.rend());
  r.kinds.assign(kinds.rbegin(), kinds.rend());
  r.finalize();
  return r;
}

const Place& PathNetwork::place(const std::string& name) const {
  for (const auto& p : places)
    if (p.name == name) return p;
  throw Error("sim: no place named '" + name + "' in the world");
}

Path PathNetwork::drive_path(const std::string& name) const {
  if (name == "A" || name == "a") return a;
  if (name == "B" || name == "b") return b;
  if (name == "C" || name == "c") {
    // §4.3: C was driven as a round trip (forward pass, then backward pass).
    Path r = c;
    r.name = "C";
    const Path back = c.reversed("C");
    r.points.insert(r.points.end(), back.points.begin() + 1, back.points.end());
    r.widths.insert(r.widths.end(), back.widths.begin() + 1, back.widths.end());
    r.kinds.insert(r.kinds.end(), back.kinds.begin() + 1, back.kinds.end());
    r.finalize();
    return r;
  }
  throw Error("sim: unknown path '" + name + "' (expected A, B or C)");
}

void PathNetwork::build_index() {
  bbox_min = Eigen::Vector2d::Constant(1e18);
  bbox_max = Eigen::Vector2d::Constant(-1e18);
  for (const Path* p : all())
    for (const auto& q : p->points) {
      bbox_min = bbox_min.cwiseMin(q);
      bbox_max = bbox_max.cwiseMax(q);
    }
  const Eigen::Vector2d lo = bbox_min.array() - kIndexReach, hi = bbox_max.array() + kIndexReach;
  bx_ = static_cast<int>(std::ceil((hi.x() - lo.x()) / cell_)) + 1;
  by_ = static_cast<int>(std::ceil((hi.y() - lo.y()) / cell_)) + 1;
  buckets_.assign(static_cast<size_t>(bx_) * by_, {});
  const auto paths = all();
  const int reach = static_cast<int>(std::ceil(kIndexReach / cell_)) + 1;
  for (std::uint8_t k = 0; k < paths.size(); ++k) {
    const Path& p = *paths[k];
    for (std::uint32_t i = 0; i + 1 < p.points.size(); ++i) {
      const Eigen::Vector2d m = 0.5 * (p.points[i] + p.points[i + 1]) - lo;
      const int cx = static_cast<int>(m.x() / cell_), cy = static_cast<int>(m.y() / cell_);
      for (int y = std::max(0, cy - reach); y <= std::min(by_ - 1, cy + reach); ++y)
        for (int x = std::max(0, cx - reach); x <= std::min(bx_ - 1, cx + reach); ++x)
          buckets_[static_cast<size_t>(y) * bx_ + x].push_back({k, i});
    }
  }
}

PathNetwork::Corridor PathNetwork::corridor(const Eigen::Vector2d& p) const {
  Corridor out;
  out.edge_distance = out.centre_distance = 1e9;
  if (buckets_.empty()) return out;
  const Eigen::Vector2d lo = bbox_min.array() - kIndexReach;
  const int cx = static_cast<int>(std::floor((p.x() - lo.x()) / cell_));
  const int cy = static_cast<int>(std::floor((p.y() - lo.y()) / cell_));
  if (cx < 0 || cy < 0 || cx >= bx_ || cy >= by_) return out;
  const auto paths = all();
  for (const auto& [k, i] : buckets_[static_cast<size_t>(cy) * bx_ + cx]) {
    const Path& path = *paths[k];
    const Eigen::Vector2d a = path.points[i], d = path.points[i + 1] - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (a + t * d - p).norm();
    const double w = path.widths[i] + t * (path.widths[i + 1] - path.widths[i]);
    const double edge = dist - 0.5 * w;
    if (edge < out.edge_distance) {
      out.edge_distance = edge;
      out.centre_distance = dist;
      out.arc = path.s[i] + t * std::sqrt(len2);
      out.kind = path.kinds[i];
      out.path = &path;
    }
  }
  return out;
}

namespace {

// Centripetal-free uniform Catmull–Rom through the control points, sampled every ≈ `step` metres.
std::vector<Eigen::Vector2d> spline(const std::vector<Eigen::Vector2d>& c, double step) {
  std::vector<Eigen::Vector2d> out;
  for (size_t i = 0; i + 1 < c.size(); ++i) {
    const Eigen::Vector2d p0 = c[i == 0 ? 0 : i - 1], p1 = c[i], p2 = c[i + 1];
    const Eigen::Vector2d p3 = c[std::min(i + 2, c.size() - 1)];
    const int n = std::max(1, static_cast<int>(std::ceil((p2 - p1).norm() / step)));
    for (int k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) / n, t2 = t * t, t3 = t2 * t;
      out.push_back(0.5 * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 +
                           (-p0 + 3 * p1 - 3 * p2 + p3) * t3));
    }
  }
  out.push_back(c.back());
  return out;
}

std::vector<Eigen::Vector2d> resample(const std::vector<Eigen::Vector2d>& pts, double step) {
  Path tmp;
  tmp.points = pts;
  tmp.finalize();
  const int n = std::max(1, static_cast<int>(std::round(tmp.length() / step)));
  std::vector<Eigen::Vector2d> out;
  out.reserve(n + 1);
  for (int k = 0; k <= n; ++k) out.push_back(tmp.at(tmp.length() * k / n));
  return out;
}

// Adds a smooth lateral meander of amplitude `amp` (zero where `taper` says so), returning the new polyline.
template <class Taper>
std::vector<Eigen::Vector2d> meander(const std::vector<Eigen::Vector2d>& base, std::uint64_t seed, double amp,
                                     Taper taper) {
  Path tmp;
  tmp.points = base;
  tmp.finalize();
  std::vector<Eigen::Vector2d> out(base.size());
  for (size_t i = 0; i < base.size(); ++i) {
    const double sa = tmp.s[i];
    const double h = tmp.heading_at(std::min(sa, tmp.length() - 1e-6));
    const Eigen::Vector2d normal(-std::sin(h), std::cos(h));
    const double off = amp * taper(sa, tmp.length()) * fractal_noise(seed, sa, 0.0, 80.0, 2);
    out[i] = base[i] + off * normal;
  }
  return resample(out, 1.0);
}

double poly_length(const std::vector<Eigen::Vector2d>& p) {
  double L = 0;
  for (size_t i = 1; i < p.size(); ++i) L += (p[i] - p[i - 1]).norm();
  return L;
}

// Meanders `base` until its length is `target` (bisection on the amplitude: longer with more meander).
template <class Taper>
std::vector<Eigen::Vector2d> to_length(const std::vector<Eigen::Vector2d>& base, std::uint64_t seed, double target,
                                       Taper taper) {
  double lo = 0, hi = 150;
  if (poly_length(base) >= target) return resample(base, 1.0);
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    (poly_length(meander(base, seed, mid, taper)) < target ? lo : hi) = mid;
  }
  return meander(base, seed, 0.5 * (lo + hi), taper);
}

Eigen::Vector2d jitter(Rng& r, Eigen::Vector2d p, double amount) {
  return p + Eigen::Vector2d(r.uniform(-amount, amount), r.uniform(-amount, amount));
}

double smooth_taper(double d, double ramp) { return std::clamp(d / ramp, 0.0, 1.0); }

}  // namespace

PathNetwork generate_paths(std::uint64_t seed) {
  Rng rng(seed, stream::kPaths);
  PathNetwork net;
  const Eigen::Vector2d garage(0, 0), cabin(1000, 520), gazebo(-175, -185), bridge(300, -20);

  // Path A: garage → bridge → junction → cabin, up the valley (Fig. 8).
  std::vector<Eigen::Vector2d> ca = {garage, {60, 6}};
  ca.push_back(jitter(rng, {150, -6}, 10));
  ca.push_back(jitter(rng, {240, -18}, 5));
  ca.push_back(bridge);
  ca.push_back(jitter(rng, {360, -18}, 5));
  for (Eigen::Vector2d q : {Eigen::Vector2d(430, 5), {510, 60}, {590, 140}, {670, 230}, {770, 300}, {860, 390},
                            {940, 470}})
    ca.push_back(jitter(rng, q, 12));
  ca.push_back(cabin);
  const auto a_base = resample(spline(ca, 1.0), 1.0);
  Path a_tmp;
  a_tmp.points = a_base;
  a_tmp.finalize();
  const double bridge_s = a_tmp.nearest(bridge).arc;
  const auto taper_a = [bridge_s](double sa, double L) {
    // Straight over the bridge (±30 m) and at both ends.
    return smooth_taper(std::abs(sa - bridge_s) - 30, 30) * smooth_taper(sa - 20, 40) * smooth_taper(L - sa - 10, 30);
  };
  net.a.name = "A";
  net.a.points = to_length(a_base, Rng::mix(seed ^ 0xA), 1400.0, taper_a);
  net.a.finalize();

  // Path B: A's first third, then its own foot trail south-east through the swamp, up to the cabin.
  net.shared_length = net.a.length() / 3.0;
  const auto split = net.a.nearest(net.a.at(net.shared_length));
  std::vector<Eigen::Vector2d> shared(net.a.points.begin(), net.a.points.begin() + split.segment + 1);
  const Eigen::Vector2d junction = net.a.points[split.segment];
  const double jh = net.a.heading_at(split.arc);
  std::vector<Eigen::Vector2d> cb = {junction, junction + 25.0 * Eigen::Vector2d(std::cos(jh), std::sin(jh))};
  const Eigen::Vector2d swamp_a = jitter(rng, {730, 50}, 8), swamp_b = jitter(rng, {810, 120}, 8);
  for (Eigen::Vector2d q : {Eigen::Vector2d(540, -30), {630, -10}}) cb.push_back(jitter(rng, q, 12));
  cb.push_back(swamp_a);
  cb.push_back(swamp_b);
  for (Eigen::Vector2d q : {Eigen::Vector2d(880, 220), {940, 330}}) cb.push_back(jitter(rng, q, 12));
  cb.push_back({990, 430});
  cb.push_back({1000, 480});
  cb.push_back(cabin);
  const auto b_base = resample(spline(cb, 1.0), 1.0);
  const auto taper_b = [](double sa, double L) { return smooth_taper(sa - 30, 40) * smooth_taper(L - sa - 40, 40); };
  const auto b_own = to_length(b_base, Rng::mix(seed ^ 0xB), 1500.0 - split.arc, taper_b);
  net.b.name = "B";
  net.b.points = shared;
  net.b.points.insert(net.b.points.end(), b_own.begin() + 1, b_own.end());
  net.b.finalize();

  // Path C: the forest road to the gazebo (one way; driven as a round trip).
  std::vector<Eigen::Vector2d> cc = {garage, jitter(rng, {-30, -25}, 4), jitter(rng, {-90, -80}, 8),
                                     jitter(rng, {-150, -140}, 8), gazebo};
  net.c.name = "C";
  net.c.points = to_length(resample(spline(cc, 1.0), 1.0), Rng::mix(seed ^ 0xC), 250.0,
                           [](double sa, double L) { return smooth_taper(sa - 20, 30) * smooth_taper(L - sa - 20, 30); });
  net.c.finalize();

  // Widths: ski trail ≥ 4.5 m, foot trail narrower (§4.3: "multiple areas of path B have a lower width than
  // the expected 4.5 m"), forest road ≥ 9.1 m except a narrow stretch before the gazebo (Fig. 14's circle).
  const std::uint64_t wseed = Rng::mix(seed ^ 0x5EED);
  auto fill = [&](Path& p, auto width_fn) {
    p.widths.resize(p.points.size());
    p.kinds.resize(p.points.size());
    for (size_t i = 0; i < p.points.size(); ++i) {
      const auto [w, k] = width_fn(p.s[i], p.length());
      p.widths[i] = w;
      p.kinds[i] = k;
    }
  };
  auto ski = [&](double sa) { return 4.6 + 1.2 * (0.5 + 0.5 * value_noise(wseed, sa, 0, 60)); };
  fill(net.a, [&](double sa, double) { return std::pair{ski(sa), PathKind::SkiTrail}; });
  fill(net.b, [&](double sa, double) {
    if (sa <= net.shared_length) return std::pair{ski(sa), PathKind::SkiTrail};
    return std::pair{3.0 + 1.6 * (0.5 + 0.5 * value_noise(wseed + 1, sa, 0, 40)), PathKind::FootTrail};
  });
  fill(net.c, [&](double sa, double L) {
    if (sa > L - 45 && sa < L - 15) return std::pair{5.0, PathKind::FootTrail};
    return std::pair{9.6 + 1.0 * (0.5 + 0.5 * value_noise(wseed + 2, sa, 0, 50)), PathKind::Road};
  });

  net.swamp_begin = net.b.nearest(swamp_a).arc;
  net.swamp_end = net.b.nearest(swamp_b).arc;
  if (net.swamp_end < net.swamp_begin) std::swap(net.swamp_begin, net.swamp_end);

  // The river: crosses A at the bridge, square to the trail, meandering north and south.
  // The meander is zero around the bridge, so the final A still passes through the bridge control point.
  const double bridge_arc = net.a.nearest(bridge).arc;
  const double bh = net.a.heading_at(bridge_arc);
  const Eigen::Vector2d across(-std::sin(bh), std::cos(bh));
  const Eigen::Vector2d along(std::cos(bh), std::sin(bh));
  const Eigen::Vector2d bridge_pos = net.a.at(bridge_arc);
  for (double t = -900; t <= 900; t += 5) {
    const double wig = std::abs(t) < 40 ? 0.0 : 25.0 * value_noise(Rng::mix(seed ^ 0x71), t, 0, 150) * smooth_taper(std::abs(t) - 40, 60);
    net.river.points.push_back(bridge_pos + t * across + wig * along);
  }

  net.places = {{"garage", garage},
                {"cabin", cabin},
                {"gazebo", gazebo},
                {"bridge", bridge_pos},
                {"junction", junction},
                {"swamp", net.b.at(0.5 * (net.swamp_begin + net.swamp_end))}};
  net.build_index();
  return net;
}

}  // namespace wiln::sim
