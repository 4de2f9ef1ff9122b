// Internal: a 3-D kd-tree over a vector of points (nanoflann), for nearest-neighbour queries in
// trimming, spacing estimates, normal-orientation votes and evaluation.
#pragma once
#include <Eigen/Core>
#include <nanoflann.hpp>

#include <cstdint>
#include <vector>

namespace sdmvs::geometry_internal {

class PointKdTree {
 public:
  // `points` must outlive the tree and stay unchanged.
  explicit PointKdTree(const std::vector<Eigen::Vector3f>& points)
      : adaptor_{&points}, index_(3, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}

  size_t size() const { return adaptor_.points->size(); }

  // Index of the nearest point (the tree must not be empty); *squared_distance in double,
  // recomputed from the coordinates so that it does not depend on the tree's arithmetic.
  uint32_t Nearest(const Eigen::Vector3f& query, double* squared_distance) const {
    uint32_t index = 0;
    float sq = 0;
    index_.knnSearch(query.data(), 1, &index, &sq);
    if (squared_distance != nullptr) {
      *squared_distance =
          ((*adaptor_.points)[index].cast<double>() - query.cast<double>()).squaredNorm();
    }
    return index;
  }

  // Up to k nearest points, closest first; returns how many were found.
  size_t Knn(const Eigen::Vector3f& query, size_t k, std::vector<uint32_t>* indices,
             std::vector<float>* squared_distances) const {
    indices->resize(k);
    squared_distances->resize(k);
    const size_t found = index_.knnSearch(query.data(), k, indices->data(), squared_distances->data());
    indices->resize(found);
    squared_distances->resize(found);
    return found;
  }

 private:
  struct Adaptor {
    const std::vector<Eigen::Vector3f>* points;
    size_t kdtree_get_point_count() const { return points->size(); }
    float kdtree_get_pt(size_t i, size_t dim) const { return (*points)[i][static_cast<int>(dim)]; }
    template <class BoundingBox>
    bool kdtree_get_bbox(BoundingBox&) const { return false; }
  };
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>,
                                                     Adaptor, 3, uint32_t>;
  Adaptor adaptor_;
  Index index_;
};

}  // namespace sdmvs::geometry_internal
