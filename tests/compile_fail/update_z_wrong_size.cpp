// expect: kf: update\(model, z\): z is not a vector of the model's `measurement` size
// expect: z_rows = 3; int z_cols = 1; int measurement_has = 2|'1 == 1 && 3 == 2'
// A 3-vector z given to a 2-component measurement model: kf's message with both sizes, instead
// of Eigen's YOU_MIXED_MATRICES_OF_DIFFERENT_SIZES from the conversion.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

struct position_and_speed {
  using state = kf::vector<2>;
  using measurement = kf::vector<2>;
  template <class T>
  kf::vector<2, T> h(const kf::vector<2, T>& x) const {
    return x;
  }
  kf::matrix<2, 2> R(const state&) const { return kf::matrix<2, 2>::Identity(); }
};

int main() {
  kf::ukf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  const kf::vector<3> z{1.0, 0.5, 0.0};
  (void)filter.update(position_and_speed{}, z);
}
