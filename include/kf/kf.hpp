// SPDX-License-Identifier: MIT
// kf: header-only Kalman filters on Eigen. This umbrella header brings in everything public:
// the four filters (ekf, ukf, sr_ekf, sr_ukf), the covariance-health guard, their smoothers
// (RTS, unscented RTS, fixed-lag), the model concepts, states on manifolds (kf/manifold.hpp's
// pieces, kf/so3.hpp's rotations), the structure a model declares (kf::selection,
// kf::sparsity), automatic and numeric Jacobians, noise
// discretisation, the chi-square helpers, the Monte Carlo runner, observability and the error
// budget. See docs/ for how to use them. Not kf/consistency.hpp, which needs Boost.Math
// (docs/analysis.md), nor kf/simd.hpp, which needs xsimd (a model's f over SIMD lanes,
// docs/writing-a-model.md): include them yourself.
#pragma once

#include "kf/autodiff.hpp"
#include "kf/chi_square.hpp"
#include "kf/concepts.hpp"
#include "kf/covariance_health.hpp"
#include "kf/discretize.hpp"
#include "kf/dual.hpp"
#include "kf/ekf.hpp"
#include "kf/error_budget.hpp"
#include "kf/fixed_lag_smoother.hpp"
#include "kf/forward_pass.hpp"
#include "kf/manifold.hpp"
#include "kf/monte_carlo.hpp"
#include "kf/numeric_jacobian.hpp"
#include "kf/observability.hpp"
#include "kf/options.hpp"
#include "kf/random.hpp"
#include "kf/result.hpp"
#include "kf/rts_smoother.hpp"
#include "kf/selection.hpp"
#include "kf/sigma_points.hpp"
#include "kf/so3.hpp"
#include "kf/sparsity.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/types.hpp"
#include "kf/ukf.hpp"
#include "kf/version.hpp"

/// \namespace kf
/// Everything public in kf: the four filters, the concepts their models satisfy, the smoothers and
/// the analysis tools. Its nested namespace kf::detail is the implementation, not part of the API.
