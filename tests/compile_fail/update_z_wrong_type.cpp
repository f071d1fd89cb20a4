// expect: kf: update\(model, z\): z must be the model's `measurement`, a kf::vector<M>
// A plain double given where the model's measurement is a kf::vector<1>.
#include <kf/kf.hpp>

#include "valid_process_model.hpp"

int main() {
  kf::sr_ekf filter{cv{}, kf::vector<2>::Zero(), kf::matrix<2, 2>::Identity()};
  const double z = 1.0;
  (void)filter.update(position{}, z);
}
