// accelid/estimate/adaptive/covariance_kernels.hpp: the adaptive filter's two covariance kernels, written
// for the structure of its transition F and measurement H = [1 0 1 0 0 0] (adaptive_model.hpp).
//
//   predict_covariance:  P- = F P F^T + Q, symmetrised. Only the rows of a and a' (the RK4 sensitivities)
//                        and of w0 (w0 + d dt) of F differ from the identity's: 150 instead of 432
//                        multiplications.
//   joseph_update:       P <- (I - K H) P (I - K H)^T + K r K^T, symmetrised (Bar-Shalom, Li, Kirubarajan
//                        2001, ch. 5): the Joseph form itself, not its shortcut P - K S K^T, so it holds for
//                        any gain K (the finite memory applies the filter's gain to a second covariance).
// Both are noexcept, allocation-free, and work on the raw column-major storage (Eigen's element access is a
// chain of calls in unoptimised builds, where the tests run).
#pragma once

#include "accelid/estimate/adaptive/adaptive_model.hpp"

namespace accelid::adaptive {

void predict_covariance(const Jacobian& transition, const Covariance& covariance,
                        const Covariance& process_noise, Covariance& predicted) noexcept;
void joseph_update(const State& gain, double r, Covariance& covariance) noexcept;

}  // namespace accelid::adaptive
