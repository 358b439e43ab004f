// The singular values for setup-time rank decisions, compiled once.
#include "finger_lq/model/singular_values.hpp"

#include <Eigen/SVD>

namespace finger_lq::detail {

VecX singular_values(const Eigen::Ref<const MatX>& m) { return Eigen::JacobiSVD<MatX>(m).singularValues(); }

int count_singular_values_above(const Eigen::Ref<const MatX>& m, Scalar threshold) {
  const VecX s = singular_values(m);
  int count = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s[i] > threshold) ++count;
  return count;
}

}  // namespace finger_lq::detail
