// expect: kf: the process model declares `using tangent = kf::vector<K>;` and so needs
// A unit quaternion stored in 4 numbers with a 3-dimensional error, but no ⊞ and ⊟: kf cannot add
// a 3-vector correction to a 4-vector state, and says which two members it needs.
#include <kf/kf.hpp>

struct attitude_only {
  using state = kf::vector<4>;
  using tangent = kf::vector<3>;
  state f(const state& q, double) const { return q; }
  kf::matrix<3, 3> Q(const state&, double dt) const { return dt * kf::matrix<3, 3>::Identity(); }
};

int main() {
  kf::ukf filter{attitude_only{}, kf::vector<4>{1, 0, 0, 0}, kf::matrix<3, 3>::Identity()};
  (void)filter.predict(0.1);
}
