// expect: kf: update\(model, z\): z must be the model's `measurement`, a kf::vector<M>
// A plain double given where the model's measurement is a kf::vector<1>.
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
  kf::sr_ekf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  const double z = 1.0;
  (void)filter.update(position{}, z);
}
