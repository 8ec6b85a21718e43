#include "wiln/sim/mesh.hpp"

#include <cmath>

namespace wiln::sim {

const char* material_name(Material m) {
  switch (m) {
    case Material::Snow: return "snow";
    case Material::Bark: return "bark";
    case Material::Foliage: return "foliage";
    case Material::Wall: return "wall";
    case Material::Roof: return "roof";
    case Material::Water: return "water";
    case Material::Vehicle: return "vehicle";
    case Material::Count: break;
  }
  return "?";
}

float reflectivity(Material m) {
  // Snow is bright at 905 nm (≈ 0.8), conifer bark and needles dark (≈ 0.2–0.3), painted walls mid.
  switch (m) {
    case Material::Snow: return 0.80f;
    case Material::Bark: return 0.30f;
    case Material::Foliage: return 0.22f;
    case Material::Wall: return 0.50f;
    case Material::Roof: return 0.45f;
    case Material::Water: return 0.0f;
    case Material::Vehicle: return 0.60f;
    case Material::Count: break;
  }
  return 0.5f;
}

void TriangleMesh::add_triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  const auto i = static_cast<std::uint32_t>(vertices.size());
  vertices.push_back(a);
  vertices.push_back(b);
  vertices.push_back(c);
  triangles.push_back({i, i + 1, i + 2});
}

void TriangleMesh::append(const TriangleMesh& o) {
  const auto off = static_cast<std::uint32_t>(vertices.size());
  vertices.insert(vertices.end(), o.vertices.begin(), o.vertices.end());
  for (const auto& t : o.triangles) triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
}

namespace {
Eigen::Vector3f local(const Eigen::Vector3d& base, double yaw, double x, double y, double z) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return Eigen::Vector3d(base.x() + c * x - s * y, base.y() + s * x + c * y, base.z() + z).cast<float>();
}
void quad(TriangleMesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
          const Eigen::Vector3f& d) {
  const auto i = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), {a, b, c, d});
  m.triangles.push_back({i, i + 1, i + 2});
  m.triangles.push_back({i, i + 2, i + 3});
}
}  // namespace

void add_box(TriangleMesh& m, const Eigen::Vector3d& base, double length, double width, double height, double yaw) {
  const double hl = length / 2, hw = width / 2;
  Eigen::Vector3f p[8];
  for (int k = 0; k < 8; ++k)
    p[k] = local(base, yaw, (k & 1) ? hl : -hl, (k & 2) ? hw : -hw, (k & 4) ? height : 0.0);
  quad(m, p[0], p[1], p[3], p[2]);  // bottom
  quad(m, p[4], p[5], p[7], p[6]);  // top
  quad(m, p[0], p[1], p[5], p[4]);
  quad(m, p[2], p[3], p[7], p[6]);
  quad(m, p[0], p[2], p[6], p[4]);
  quad(m, p[1], p[3], p[7], p[5]);
}

void add_gable_roof(TriangleMesh& m, const Eigen::Vector3d& base, double length, double width, double rise,
                    double yaw, double overhang) {
  const double hl = length / 2 + overhang, hw = width / 2 + overhang;
  const auto a = local(base, yaw, -hl, -hw, 0), b = local(base, yaw, hl, -hw, 0);
  const auto c = local(base, yaw, hl, hw, 0), d = local(base, yaw, -hl, hw, 0);
  const auto r0 = local(base, yaw, -hl, 0, rise), r1 = local(base, yaw, hl, 0, rise);
  quad(m, a, b, r1, r0);
  quad(m, d, c, r1, r0);
  m.add_triangle(local(base, yaw, -length / 2, -width / 2, 0), local(base, yaw, -length / 2, width / 2, 0),
                 local(base, yaw, -length / 2, 0, rise * (width / 2) / hw));  // gable ends
  m.add_triangle(local(base, yaw, length / 2, -width / 2, 0), local(base, yaw, length / 2, width / 2, 0),
                 local(base, yaw, length / 2, 0, rise * (width / 2) / hw));
}

void add_cylinder(TriangleMesh& m, const Eigen::Vector3d& base, double radius, double height, int sides) {
  for (int k = 0; k < sides; ++k) {
    const double a0 = 2 * M_PI * k / sides, a1 = 2 * M_PI * (k + 1) / sides;
    const Eigen::Vector3d d0(radius * std::cos(a0), radius * std::sin(a0), 0);
    const Eigen::Vector3d d1(radius * std::cos(a1), radius * std::sin(a1), 0);
    const Eigen::Vector3d up(0, 0, height);
    quad(m, (base + d0).cast<float>(), (base + d1).cast<float>(), (base + d1 + up).cast<float>(),
         (base + d0 + up).cast<float>());
  }
}

bool Rect2::contains(const Eigen::Vector2d& p, double inflate) const {
  const Eigen::Vector2d d = p - centre;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double lx = c * d.x() + s * d.y(), ly = -s * d.x() + c * d.y();
  return std::abs(lx) <= half_length + inflate && std::abs(ly) <= half_width + inflate;
}

std::array<Eigen::Vector2d, 4> Rect2::corners() const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  std::array<Eigen::Vector2d, 4> out;
  const double sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, -1, 1};
  for (int k = 0; k < 4; ++k) {
    const double x = sx[k] * half_length, y = sy[k] * half_width;
    out[k] = centre + Eigen::Vector2d(c * x - s * y, s * x + c * y);
  }
  return out;
}

}  // namespace wiln::sim
