#include "wiln/core/point_cloud.hpp"

#include <cmath>

#include "wiln/core/error.hpp"

namespace wiln {

const Descriptor* PointCloud::find(std::string_view name) const {
  for (const auto& d : descriptors_)
    if (d.name == name) return &d;
  return nullptr;
}
Descriptor* PointCloud::find(std::string_view name) {
  for (auto& d : descriptors_)
    if (d.name == name) return &d;
  return nullptr;
}

Eigen::MatrixXf& PointCloud::add_descriptor(std::string_view name, int dim, float fill, bool is_direction) {
  if (dim <= 0) throw Error("descriptor '" + std::string(name) + "': dimension must be positive");
  Descriptor* d = find(name);
  if (!d) {
    descriptors_.push_back(Descriptor{std::string(name), {}, is_direction});
    d = &descriptors_.back();
  }
  d->data.setConstant(dim, size(), fill);
  d->is_direction = is_direction;
  return d->data;
}

Eigen::MatrixXf& PointCloud::descriptor(std::string_view name) {
  Descriptor* d = find(name);
  if (!d) throw Error("point cloud has no descriptor '" + std::string(name) + "'");
  return d->data;
}
const Eigen::MatrixXf& PointCloud::descriptor(std::string_view name) const {
  const Descriptor* d = find(name);
  if (!d) throw Error("point cloud has no descriptor '" + std::string(name) + "'");
  return d->data;
}

void PointCloud::remove_descriptor(std::string_view name) {
  std::erase_if(descriptors_, [&](const Descriptor& d) { return d.name == name; });
}

void PointCloud::resize(Index n) {
  points_.conservativeResize(3, n);
  for (auto& d : descriptors_) d.data.conservativeResize(d.data.rows(), n);
}

PointCloud PointCloud::select(std::span<const Index> indices) const {
  PointCloud out(static_cast<Index>(indices.size()));
  out.stamp = stamp;
  out.frame = frame;
  for (size_t j = 0; j < indices.size(); ++j) out.points_.col(static_cast<Index>(j)) = points_.col(indices[j]);
  for (const auto& d : descriptors_) {
    Descriptor nd{d.name, Eigen::MatrixXf(d.data.rows(), static_cast<Index>(indices.size())), d.is_direction};
    for (size_t j = 0; j < indices.size(); ++j) nd.data.col(static_cast<Index>(j)) = d.data.col(indices[j]);
    out.descriptors_.push_back(std::move(nd));
  }
  return out;
}

PointCloud::Index PointCloud::keep_if(std::span<const std::uint8_t> keep) {
  if (static_cast<Index>(keep.size()) != size()) throw Error("keep_if: mask size does not match the cloud");
  Index w = 0;
  for (Index r = 0; r < size(); ++r) {
    if (!keep[static_cast<size_t>(r)]) continue;
    if (w != r) {
      points_.col(w) = points_.col(r);
      for (auto& d : descriptors_) d.data.col(w) = d.data.col(r);
    }
    ++w;
  }
  const Index removed = size() - w;
  resize(w);
  return removed;
}

void PointCloud::append(const PointCloud& other) {
  if (other.empty()) return;
  if (empty() && descriptors_.empty()) {
    const double s = stamp;
    const std::string f = frame;
    *this = other;
    stamp = s;
    frame = f;
    return;
  }
  if (other.descriptors_.size() != descriptors_.size())
    throw Error("append: the two clouds do not have the same descriptors");
  for (const auto& d : descriptors_) {
    const Descriptor* o = other.find(d.name);
    if (!o || o->dim() != d.dim())
      throw Error("append: descriptor '" + d.name + "' is missing or has another dimension in the other cloud");
  }
  const Index n0 = size();
  resize(n0 + other.size());
  points_.rightCols(other.size()) = other.points_;
  for (auto& d : descriptors_) d.data.rightCols(other.size()) = other.find(d.name)->data;
  (void)n0;
}

void PointCloud::transform(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  points_ = (R * points_).colwise() + t;
  for (auto& d : descriptors_)
    if (d.is_direction && d.data.rows() == 3) d.data = R * d.data;
}

PointCloud PointCloud::transformed(const Eigen::Isometry3d& T) const {
  PointCloud out = *this;
  out.transform(T);
  return out;
}

PointCloud::InvalidCounts PointCloud::count_invalid() const {
  InvalidCounts c;
  for (Index i = 0; i < size(); ++i) {
    const auto p = points_.col(i);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
      ++c.non_finite;
    else if (p.x() == 0.0f && p.y() == 0.0f && p.z() == 0.0f)
      ++c.zero;
  }
  return c;
}

PointCloud::InvalidCounts PointCloud::drop_invalid(bool drop_zero) {
  InvalidCounts c;
  std::vector<std::uint8_t> keep(static_cast<size_t>(size()), 1);
  for (Index i = 0; i < size(); ++i) {
    const auto p = points_.col(i);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
      ++c.non_finite;
      keep[static_cast<size_t>(i)] = 0;
    } else if (drop_zero && p.x() == 0.0f && p.y() == 0.0f && p.z() == 0.0f) {
      ++c.zero;
      keep[static_cast<size_t>(i)] = 0;
    }
  }
  if (c.total() > 0) keep_if(keep);
  return c;
}

}  // namespace wiln
