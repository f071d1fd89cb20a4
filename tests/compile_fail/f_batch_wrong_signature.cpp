// expect: kf::ukf and kf::sr_ukf: the process model's `f_batch` must be `template <int P>
// f_batch forgets dt: the filter would silently evaluate f point by point instead, so kf says
// what the batched f must look like rather than pass over it.
#include <kf/kf.hpp>

struct forgets_dt {
  using state = kf::vector<2>;
  state f(const state& x, double dt) const { return {x[0] + dt * x[1], x[1]}; }
  template <int P>
  kf::matrix<2, P> f_batch(const kf::matrix<2, P>& points) const {
    return points;
  }
  kf::matrix<2, 2> Q(const state&, double) const { return kf::matrix<2, 2>::Identity(); }
};

int main() {
  kf::ukf filter{forgets_dt{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  (void)filter.predict(0.1);
}
