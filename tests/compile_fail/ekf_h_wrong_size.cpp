// expect: kf: the measurement model's `h` returns a kf::vector of another size than its `measurement`
// expect: h_returns = 3; int measurement_has = 2|'3 == 2'
// A template h (so the EKF would differentiate it) returning 3 components for a 2-vector
// measurement: the message names both sizes, and no Jacobian error follows it.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

struct range_and_rate {
  using state = kf::vector<2>;
  using measurement = kf::vector<2>;
  template <class T>
  kf::vector<3, T> h(const kf::vector<2, T>& x) const {
    return {x[0], x[1], x[0] + x[1]};
  }
  kf::matrix<2, 2> R(const state&) const { return kf::matrix<2, 2>::Identity(); }
};

int main() {
  kf::ekf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  (void)filter.update(range_and_rate{}, kf::vector<2>{1.0, 0.5});
}
