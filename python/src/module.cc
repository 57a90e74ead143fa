// _bacsim: the fusion core and the run-folder functions of bacsim as a Python extension module.
// The pure-Python package `bacsim` (python/bacsim/) wraps it with numpy/pandas readers.
#include "convert.h"

namespace bacsim::python {

std::vector<core::Vec3> BiasesOf(const Eigen::MatrixXd& biases, size_t n) {
  if (biases.rows() != static_cast<Eigen::Index>(n) || biases.cols() != 3)
    throw std::invalid_argument("biases: expected an array of shape (" + std::to_string(n) +
                                ", 3) (one row per IMU), got (" + std::to_string(biases.rows()) + ", " +
                                std::to_string(biases.cols()) + ")");
  std::vector<core::Vec3> out;
  for (Eigen::Index i = 0; i < biases.rows(); ++i) out.emplace_back(biases.row(i).transpose());
  return out;
}

std::vector<core::Mat3> RotationsOf(const py::array_t<double>& R, const std::string& what) {
  if (R.ndim() != 3 || R.shape(1) != 3 || R.shape(2) != 3)
    throw std::invalid_argument(what + ": expected an array of shape (K, 3, 3)");
  const auto r = R.unchecked<3>();
  std::vector<core::Mat3> out(static_cast<size_t>(R.shape(0)));
  for (py::ssize_t k = 0; k < R.shape(0); ++k)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) out[static_cast<size_t>(k)](a, b) = r(k, a, b);
  return out;
}

py::array_t<double> RotationsToArray(const std::vector<core::Mat3>& R) {
  py::array_t<double> out({static_cast<py::ssize_t>(R.size()), py::ssize_t{3}, py::ssize_t{3}});
  auto o = out.mutable_unchecked<3>();
  for (size_t k = 0; k < R.size(); ++k)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) o(static_cast<py::ssize_t>(k), a, b) = R[k](a, b);
  return out;
}

}  // namespace bacsim::python

PYBIND11_MODULE(_bacsim, m) {
  m.doc() = "bacsim's fusion core (AVE, BAC, hybrids, online BAC, the estimator registry) and run folders";
#ifdef BACSIM_VERSION
  m.attr("__version__") = BACSIM_VERSION;
#endif
  bacsim::python::BindFusion(m);
  bacsim::python::BindOnlineBac(m);
  bacsim::python::BindResults(m);
  bacsim::python::BindData(m);
}
