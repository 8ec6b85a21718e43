#include "scenes.hpp"

#include <cmath>

namespace wiln::test {

namespace {
struct Sampler {
  std::mt19937_64& rng;
  std::vector<Eigen::Vector3f> pts;
  float noise;
  float u(float a, float b) { return std::uniform_real_distribution<float>(a, b)(rng); }
  float g() { return noise > 0 ? std::normal_distribution<float>(0, noise)(rng) : 0.0f; }
  void add(const Eigen::Vector3f& p, const Eigen::Vector3f& n) { pts.push_back(p + g() * n); }
  void rect(const Eigen::Vector3f& o, const Eigen::Vector3f& a, const Eigen::Vector3f& b, int count) {
    const Eigen::Vector3f n = a.cross(b).normalized();
    for (int i = 0; i < count; ++i) add(o + u(0, 1) * a + u(0, 1) * b, n);
  }
  void cylinder(const Eigen::Vector3f& base, float r, float h, int count) {
    for (int i = 0; i < count; ++i) {
      const float t = u(0, 2 * static_cast<float>(M_PI));
      const Eigen::Vector3f n(std::cos(t), std::sin(t), 0);
      add(base + r * n + Eigen::Vector3f(0, 0, u(0, h)), n);
    }
  }
};
}  // namespace

PointCloud courtyard(std::mt19937_64& rng, int n, float noise_sigma) {
  Sampler s{rng, {}, noise_sigma};
  s.pts.reserve(static_cast<size_t>(n));
  const int ground = n * 3 / 10, walls = n * 4 / 10, boxes = n * 15 / 100;
  const int trunks = n - ground - walls - boxes;
  s.rect({-20, -20, -1.5f}, {40, 0, 0}, {0, 40, 0}, ground);
  // Walls: not parallel to each other or to the axes, so every direction is constrained.
  s.rect({18, -15, -1.5f}, {3, 30, 0}, {0, 0, 6}, walls / 4);
  s.rect({-17, -12, -1.5f}, {-2, 25, 0}, {0, 0, 4}, walls / 4);
  s.rect({-15, 16, -1.5f}, {28, 4, 0}, {0, 0, 5}, walls / 4);
  s.rect({-12, -19, -1.5f}, {26, -2, 0}, {0, 0, 3}, walls / 4);
  // Boxes: tops and sides give roll / pitch constraints at several heights.
  for (int b = 0; b < 3; ++b) {
    const Eigen::Vector3f o(-8.0f + 7.0f * b, 4.0f - 5.0f * b, -1.5f);
    const int m = boxes / 9;
    s.rect(o + Eigen::Vector3f(0, 0, 1.2f + b * 0.4f), {2, 0, 0}, {0, 1.5f, 0}, m * 3);
    s.rect(o, {2, 0, 0}, {0, 0, 1.2f + b * 0.4f}, m * 3);
    s.rect(o, {0, 1.5f, 0}, {0, 0, 1.2f + b * 0.4f}, m * 3);
  }
  for (int t = 0; t < 8; ++t) {
    const float a = 0.8f * t;
    s.cylinder({9.0f * std::cos(a) + 1, 9.0f * std::sin(a) - 1, -1.5f}, 0.2f + 0.05f * t, 5, trunks / 8);
  }
  PointCloud c(static_cast<Eigen::Index>(s.pts.size()));
  for (size_t i = 0; i < s.pts.size(); ++i) c.points().col(static_cast<Eigen::Index>(i)) = s.pts[i];
  return c;
}

PointCloud plane(std::mt19937_64& rng, int n, float size) {
  std::uniform_real_distribution<float> u(-size, size);
  PointCloud c(n);
  for (int i = 0; i < n; ++i) c.points().col(i) = Eigen::Vector3f(u(rng), u(rng), 0);
  return c;
}

}  // namespace wiln::test
