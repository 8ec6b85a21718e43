#pragma once
// k-nearest-neighbour search over a fixed 3-D point set: nanoflann's kd-tree (libnabo's equivalent in
// libpointmatcher), with libnabo's semantics for the two matcher parameters of Table 1:
//  - max_distance d_max prunes by true Euclidean distance (neighbours farther away are not returned);
//  - epsilon ε: a returned neighbour is within (1+ε)× the true neighbour distance (Arya & Mount 1993).
//    nanoflann applies its eps to *squared* distances, so ε is passed as (1+ε)² − 1.
#include <Eigen/Core>
#include <cstdint>
#include <memory>

namespace wiln::registration {

// Inserts (d, index) into the ascending list dist[0..count) of capacity k, dropping the worst when full.
// Returns the new count. k is small (≤ a few tens): insertion sort beats a heap.
inline int insert_sorted(float d, std::uint32_t index, float* dist, std::uint32_t* idx, int count, int k) {
  if (count == k && d >= dist[k - 1]) return count;
  int i = count < k ? count : k - 1;
  while (i > 0 && dist[i - 1] > d) {
    dist[i] = dist[i - 1];
    idx[i] = idx[i - 1];
    --i;
  }
  dist[i] = d;
  idx[i] = index;
  return count < k ? count + 1 : count;
}

class KdTree {
 public:
  using Points = Eigen::Matrix<float, 3, Eigen::Dynamic>;
  // The tree keeps a reference to `points`: they must outlive it and stay unchanged.
  explicit KdTree(const Points& points, int leaf_size = 12);
  ~KdTree();
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  Eigen::Index size() const;
  const Points& points() const;

  // Up to k neighbours of `query` closer than max_distance, sorted by distance. Writes indices and squared
  // distances; returns how many were found (< k when fewer lie within max_distance).
  int knn(const float* query, int k, float max_distance, float epsilon, std::uint32_t* indices,
          float* sq_distances) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wiln::registration
