// Composes BAC from three IMUs with the installed fusion core; exit 0 when the composed rate is
// the true one.
#include <bacsim/fusion/estimators.h>

#include <cstdio>

int main() {
  namespace bf = bacsim::fusion;
  namespace bc = bacsim::core;
  std::vector<bf::GyroCalibration> c(3);
  c[1].R_m_i = bc::Exp(bc::Vec3(0.03, -0.02, 0.01));
  c[2].R_m_i = bc::Exp(bc::Vec3(-0.01, 0.04, 0.02));
  Eigen::MatrixXd mse(3, 3);
  mse << 1, 2, 3, 3, 1, 2, 2, 3, 1;
  const auto f = bf::MakeBac(bf::ChooseBestAxes(mse, c), c, std::vector<bc::Vec3>(3, bc::Vec3::Zero()));
  const bc::Vec3 w_m(0.3, -0.2, 0.5);
  Eigen::VectorXd w(9);
  for (int i = 0; i < 3; ++i) w.segment<3>(3 * i) = c[i].R_m_i.transpose() * w_m;
  const double err = (f.Apply(w) - w_m).norm();
  std::printf("composed-rate error %.3g rad/s\n", err);
  return err < 1e-12 ? 0 : 1;
}
