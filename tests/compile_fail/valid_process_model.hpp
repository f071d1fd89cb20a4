// SPDX-License-Identifier: MIT
// A correct process model (constant velocity, template f for automatic differentiation) and a
// correct measurement of its position, shared by the compile-fail cases whose mistake is elsewhere:
// in the measurement model, the scheme, or the z given to update.
#pragma once

#include <kf/kf.hpp>

struct cv {
  using state = kf::vector<2>;
  template <class T>
  kf::vector<2, T> f(const kf::vector<2, T>& x, double dt) const {
    return {x[0] + dt * x[1], x[1]};
  }
  kf::matrix<2, 2> Q(const state&, double) const { return kf::matrix<2, 2>::Identity(); }
};

struct position {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  template <class T>
  kf::vector<1, T> h(const kf::vector<2, T>& x) const {
    return kf::vector<1, T>{x[0]};
  }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>::Identity(); }
};
