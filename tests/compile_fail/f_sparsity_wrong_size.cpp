// expect: kf: the process model's `F_sparsity` must be a `static constexpr kf::sparsity<K, K>
// F_sparsity describes a 3 × 3 F for a 2-state model: kf checks its type at the model and says
// what it must be, before any filter multiplies by it.
#include <kf/kf.hpp>

struct wrong_pattern {
  using state = kf::vector<2>;
  static constexpr auto F_sparsity = kf::sparsity<3, 3>::identity().with({{0, 1}});
  state f(const state& x, double dt) const { return {x[0] + dt * x[1], x[1]}; }
  kf::matrix<2, 2> F(const state&, double dt) const {
    return kf::matrix<2, 2>{{1.0, dt}, {0.0, 1.0}};
  }
  kf::matrix<2, 2> Q(const state&, double) const { return kf::matrix<2, 2>::Identity(); }
};

int main() {
  kf::ekf filter{wrong_pattern{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  (void)filter.predict(0.1);
}
