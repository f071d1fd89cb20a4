// expect: kf: update\(model, z\): z's scalar is not the measurement's
// A float measurement given to a double filter: Eigen does not convert scalars implicitly.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

struct position {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  template <class T>
  kf::vector<1, T> h(const kf::vector<2, T>& x) const {
    return kf::vector<1, T>{x[0]};
  }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>::Identity(); }
};

int main() {
  kf::sr_ukf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  const kf::vector<1, float> z{1.0f};
  (void)filter.update(position{}, z);
}
