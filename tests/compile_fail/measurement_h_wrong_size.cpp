// expect: kf: the measurement model's `h` returns a kf::vector of another size than its `measurement`
// expect: h_returns = 2; int measurement_has = 1|'2 == 1'
// A measurement model whose h returns the wrong size (2 components for a 1-vector measurement):
// the message names both sizes.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

struct sensor {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  kf::vector<2> h(const state& x) const { return x; }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>::Identity(); }
};

int main() {
  kf::sr_ukf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  (void)filter.update(sensor{}, kf::vector<1>{1.0});
}
