// expect: kf: the measurement model needs `measurement h\(const state& x\) const`
// A measurement model that forgot h.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

struct sensor {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>::Identity(); }
};

int main() {
  kf::ukf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  (void)filter.update(sensor{}, kf::vector<1>{1.0});
}
