#include "wiln/registration/kdtree.hpp"

#include <cmath>
#include <limits>
#include <nanoflann.hpp>

namespace wiln::registration {

namespace {

struct CloudAdaptor {
  const KdTree::Points& pts;
  size_t kdtree_get_point_count() const { return static_cast<size_t>(pts.cols()); }
  float kdtree_get_pt(size_t i, size_t d) const { return pts(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(i)); }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

// A k-best result set that starts with worst distance d_max² instead of +inf, so that the search prunes by
// d_max from the first node (nanoflann's KNNResultSet has no radius bound).
class BoundedKnnResult {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;
  BoundedKnnResult(int k, float max_sq, IndexType* idx, float* dist) : k_(k), idx_(idx), dist_(dist), worst_(max_sq) {}
  bool full() const { return count_ == k_; }
  float worstDist() const { return worst_; }
  bool addPoint(float d, IndexType index) {
    if (d >= worst_) return true;
    count_ = insert_sorted(d, index, dist_, idx_, count_, k_);
    if (count_ == k_) worst_ = dist_[k_ - 1];
    return true;
  }
  int size() const { return count_; }

 private:
  int k_;
  int count_ = 0;
  IndexType* idx_;
  float* dist_;
  float worst_;
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3,
                                                 std::uint32_t>;
}  // namespace

struct KdTree::Impl {
  CloudAdaptor adaptor;
  Tree tree;
  Impl(const Points& p, int leaf) : adaptor{p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(leaf)) {}
};

KdTree::KdTree(const Points& points, int leaf_size) : impl_(std::make_unique<Impl>(points, leaf_size)) {}
KdTree::~KdTree() = default;

Eigen::Index KdTree::size() const { return impl_->adaptor.pts.cols(); }
const KdTree::Points& KdTree::points() const { return impl_->adaptor.pts; }

int KdTree::knn(const float* query, int k, float max_distance, float epsilon, std::uint32_t* indices,
                float* sq_distances) const {
  if (k <= 0 || size() == 0) return 0;
  const float max_sq = std::isfinite(max_distance) ? max_distance * max_distance : std::numeric_limits<float>::max();
  BoundedKnnResult result(k, max_sq, indices, sq_distances);
  const float e = (1.0f + epsilon) * (1.0f + epsilon) - 1.0f;
  impl_->tree.findNeighbors(result, query, nanoflann::SearchParams(32, e));
  return result.size();
}

}  // namespace wiln::registration
