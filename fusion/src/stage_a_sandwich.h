// Stage A's sandwich covariance (heteroscedasticity- and autocorrelation-consistent), internal.
//
// With the orientation and bias states marginalised, the calibration parameters p = (C, R_m_i)
// move at first order by dp = -I^-1 A^T e, where A = J_p - J_s H_ss^-1 H_sp is the whitened
// Jacobian of p with the states' columns projected out (n residual rows x 9), I = A^T A the
// information (the Schur complement) and e the whitened errors. (J^T W J)^-1 = I^-1 is Cov(dp)
// only when e is white with unit variance; in general Cov(dp) = I^-1 S I^-1 with S = Cov(A^T e).
//
// S from the residuals r (Newey and West 1987, "A simple, positive semi-definite,
// heteroskedasticity and autocorrelation consistent covariance matrix", Econometrica 55(3)):
// group the rows by the reference interval t they belong to, s_t = sum_{rows of t} A_row^T r_row,
//   S_hat = G_0 + sum_{l=1}^{L} (1 - l / (L + 1)) (G_l + G_l^T),   G_l = sum_t s_(t+l) s_t^T
// (Bartlett kernel, positive semi-definite by construction). The bandwidth L (in reference
// intervals) comes from the data by Andrews (1991), "Heteroskedasticity and autocorrelation
// consistent covariance matrix estimation", Econometrica 59(3), eq. (6.4): an AR(1) fitted to
// each standardised component a of s_t,
//   alpha = sum_a 4 rho_a^2 s_a^4 / ((1 - rho_a)^6 (1 + rho_a)^2) / sum_a s_a^4 / (1 - rho_a)^4,
//   L = 1.1447 (alpha T)^(1/3),      s_a^2 = 1 - rho_a^2 (unit-variance components),
// kept within [min_bandwidth, T / 4].
//
// The leverage correction. The residuals are not the errors: r = (I - P) e with P the projection
// on the columns of the whole Jacobian, and stage A's states (3 orientation + 3 bias per reference
// interval against 9 residuals) absorb two thirds of every interval's residual locally, so S_hat
// falls short of S even when the noise model holds (measured: NEES(R_m_i) 4.5 instead of 3 on
// iid synthetic frames). The shortfall is a property of the Jacobian, not of the errors: under the
// model (e white, unit variance, S = I) the expectation of S_hat is some S_0 != I, estimated by
// drawing e (fixed seed), projecting it with the same Jacobian (residual_of) and applying the same
// estimator with the same L, averaged over `draws`. In the information's whitened coordinates
// (I = U D U^T, T = D^-1/2 U^T, M = T S_hat T^T, M_0 = T S_0 T^T) the corrected long-run covariance
// is M_c = M_0^-1/2 M M_0^-1/2, exact in expectation for white errors (M_c -> I, the covariance ->
// I^-1) and the same relative correction for any other; the covariance is T^T M_c T. The idea is
// the leverage adjustment of MacKinnon and White (1985), "Some heteroskedasticity-consistent
// covariance matrix estimators with improved finite sample properties", J. Econometrics 29(3),
// there per observation in closed form, here for the whole kernel estimate by simulation.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

namespace bacsim::fusion::internal {

struct SandwichResult {
  Eigen::Matrix<double, 9, 9> cov;  // I^-1 S I^-1 with S leverage-corrected
  int bandwidth = 0;                // [reference intervals] L used
  bool ok = false;                  // false: I is (near) singular, no sandwich (cov unset)
};

// A: n x 9 (projected Jacobian rows), r: n residuals at the optimum, group: the reference
// interval of each row in [0, T). info: I = A^T A. bandwidth <= 0: from the data (Andrews' AR(1)
// plug-in, at least min_bandwidth); > 0: that L. residual_of(e) = (I - P) e for a whitened error
// vector e of n rows; draws of it (seeded by seed) estimate the leverage correction.
SandwichResult SandwichCovariance(const Eigen::MatrixXd& A, const Eigen::VectorXd& r, const std::vector<int>& group,
                                  int T, const Eigen::Matrix<double, 9, 9>& info, int bandwidth, int min_bandwidth,
                                  const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& residual_of, int draws,
                                  uint64_t seed);

}  // namespace bacsim::fusion::internal
