// expect: kf: the measurement model.s `H` must return .* or a kf::selection<i, ...> of M indices below N
// H selects component 2 of a 2-state model: the selection is checked at the model, with the
// message of a wrong-shaped H.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

struct sensor {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  measurement h(const state& x) const { return measurement{x[1]}; }
  kf::selection<2> H(const state&) const { return {}; }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>::Identity(); }
};

int main() {
  kf::ekf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  (void)filter.update(sensor{}, kf::vector<1>{1.0});
}
