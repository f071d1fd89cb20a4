// expect: kf: the process model declares `using tangent = kf::vector<K>;` and so needs
// ⊞ written for a state-sized correction (4) where the model's tangent has 3 components: the shapes
// of boxplus and boxminus are checked against the tangent, and the message gives both signatures.
#include <kf/kf.hpp>
#include <kf/so3.hpp>

struct attitude_only {
  using state = kf::vector<4>;
  using tangent = kf::vector<3>;
  state f(const state& q, double) const { return q; }
  kf::matrix<3, 3> Q(const state&, double dt) const { return dt * kf::matrix<3, 3>::Identity(); }
  state boxplus(const state& q, const state& d) const { return (q + d).normalized(); }
  tangent boxminus(const state& a, const state& b) const { return kf::so3::boxminus(a, b); }
};

int main() {
  kf::ekf filter{attitude_only{}, kf::vector<4>{1, 0, 0, 0}, kf::matrix<3, 3>::Identity()};
  (void)filter.predict(0.1);
}
