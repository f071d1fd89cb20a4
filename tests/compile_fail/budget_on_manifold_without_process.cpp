// expect: not the budget's error vector \(a state on a manifold\?\); pass the process model too
// An error budget over a 6-dimensional error, asked to linearise a measurement of the 7-number
// quaternion AHRS state without the process model that knows its ⊞: one message, naming the
// overload to call instead.
#include <kf/error_budget.hpp>

#include "../support/quaternion_ahrs.hpp"

int main() {
  kf::error_budget<6> budget(kf::matrix<6, 6>::Identity());
  kf::vector<7> x = kf::vector<7>::Zero();
  x[0] = 1;
  (void)budget.update("accelerometer", kf::testing::accelerometer, x);
}
