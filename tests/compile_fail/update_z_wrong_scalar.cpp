// expect: kf: update\(model, z\): z's scalar is not the measurement's
// A float measurement given to a double filter: Eigen does not convert scalars implicitly.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

int main() {
  kf::sr_ukf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  const kf::vector<1, float> z{1.0f};
  (void)filter.update(position{}, z);
}
