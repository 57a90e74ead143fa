#include "stage_a_sandwich.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace bacsim::fusion::internal {

using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

namespace {

// s_t: the score of each reference interval, its mean (what is left of the zero gradient) removed.
std::vector<Vec9> Scores(const Eigen::MatrixXd& A, const Eigen::VectorXd& r, const std::vector<int>& group, int T) {
  std::vector<Vec9> s(T, Vec9::Zero());
  for (Eigen::Index k = 0; k < r.size(); ++k) s[group[k]] += A.row(k).transpose() * r(k);
  Vec9 mean = Vec9::Zero();
  for (const auto& v : s) mean += v;
  mean /= T;
  for (auto& v : s) v -= mean;
  return s;
}

// Andrews (1991) eq. (6.4), Bartlett kernel, AR(1) per standardised component of s_t.
double AndrewsBandwidth(const std::vector<Vec9>& s) {
  const int T = static_cast<int>(s.size());
  double num = 0.0, den = 0.0;
  for (int a = 0; a < 9; ++a) {
    double g0 = 0.0, g1 = 0.0;
    for (int t = 0; t < T; ++t) g0 += s[t](a) * s[t](a);
    for (int t = 1; t < T; ++t) g1 += s[t](a) * s[t - 1](a);
    if (!(g0 > 0.0)) continue;
    const double rho = std::clamp(g1 / g0, -0.97, 0.97);
    const double s2 = 1.0 - rho * rho;  // innovation variance of a unit-variance AR(1)
    num += 4.0 * rho * rho * s2 * s2 / (std::pow(1.0 - rho, 6) * std::pow(1.0 + rho, 2));
    den += s2 * s2 / std::pow(1.0 - rho, 4);
  }
  if (!(den > 0.0)) return 0.0;
  return 1.1447 * std::cbrt(num / den * T);
}

Mat9 Bartlett(const std::vector<Vec9>& s, int L) {
  const int T = static_cast<int>(s.size());
  Mat9 S = Mat9::Zero();
  for (int t = 0; t < T; ++t) S += s[t] * s[t].transpose();
  for (int l = 1; l <= L; ++l) {
    Mat9 G = Mat9::Zero();
    for (int t = l; t < T; ++t) G += s[t] * s[t - l].transpose();
    S += (1.0 - static_cast<double>(l) / (L + 1)) * (G + G.transpose());
  }
  return 0.5 * (S + S.transpose());
}

// X^p of a symmetric positive semi-definite X, eigenvalues floored at floor.
Mat9 SymPow(const Mat9& X, double p, double floor) {
  const Eigen::SelfAdjointEigenSolver<Mat9> es(X);
  Vec9 d = es.eigenvalues();
  for (int k = 0; k < 9; ++k) d(k) = std::pow(std::max(d(k), floor), p);
  return es.eigenvectors() * d.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

SandwichResult SandwichCovariance(const Eigen::MatrixXd& A, const Eigen::VectorXd& r, const std::vector<int>& group,
                                  int T, const Mat9& info, int bandwidth, int min_bandwidth,
                                  const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& residual_of, int draws,
                                  uint64_t seed) {
  if (A.cols() != 9 || A.rows() != r.size() || static_cast<Eigen::Index>(group.size()) != r.size() || T < 1 ||
      draws < 1)
    throw std::invalid_argument("SandwichCovariance: inconsistent sizes");
  for (int g : group)
    if (g < 0 || g >= T) throw std::invalid_argument("SandwichCovariance: a row's group is outside [0, T)");
  SandwichResult out;
  const Eigen::SelfAdjointEigenSolver<Mat9> es(0.5 * (info + info.transpose()));
  const Vec9 d = es.eigenvalues();
  if (!(d.minCoeff() > 1e-12 * d.maxCoeff())) return out;  // unobservable: the information says so
  const Mat9 Tw = d.cwiseSqrt().cwiseInverse().asDiagonal() * es.eigenvectors().transpose();  // D^-1/2 U^T

  const std::vector<Vec9> s = Scores(A, r, group, T);
  int L = bandwidth;
  if (L <= 0) L = std::max(min_bandwidth, static_cast<int>(std::ceil(AndrewsBandwidth(s))));
  L = std::clamp(L, 0, std::max(0, T / 4));
  out.bandwidth = L;
  const Mat9 M = Tw * Bartlett(s, L) * Tw.transpose();

  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Mat9 M0 = Mat9::Zero();
  Eigen::VectorXd e(r.size());
  for (int k = 0; k < draws; ++k) {
    for (Eigen::Index q = 0; q < e.size(); ++q) e(q) = normal(rng);
    const Eigen::VectorXd re = residual_of(e);
    M0 += Tw * Bartlett(Scores(A, re, group, T), L) * Tw.transpose() / draws;
  }
  const Mat9 M0_inv_half = SymPow(0.5 * (M0 + M0.transpose()), -0.5, 1e-6);
  const Mat9 Mc = M0_inv_half * M * M0_inv_half;
  out.cov = Tw.transpose() * Mc * Tw;
  out.cov = 0.5 * (out.cov + out.cov.transpose()).eval();
  out.ok = out.cov.allFinite();
  return out;
}

}  // namespace bacsim::fusion::internal
