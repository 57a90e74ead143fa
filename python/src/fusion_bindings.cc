// The fusion core on numpy arrays: calibrations, the affine estimators (single IMU, AVE, BAC, the
// hybrids, any registered one), BAC's window MSE and choice, SO(3) helpers.
#include <set>

#include "bacsim/fusion/estimator_registry.h"
#include "bacsim/fusion/streaming.h"
#include "bacsim/fusion/estimators.h"
#include "bacsim/fusion/hybrid.h"
#include "bacsim/fusion/protocol_defaults.h"
#include "bacsim/core/so3.h"
#include "convert.h"

namespace bacsim::python {
namespace {

using fusion::BacChoice;
using fusion::GyroCalibration;
using fusion::LinearFusion;

// The estimator applied to each row of rates: (3N,) -> (3,), or (K, 3N) -> (K, 3).
py::object Apply(const LinearFusion& f, const py::array_t<double, py::array::c_style | py::array::forcecast>& w) {
  const Eigen::Index n3 = f.M.cols();
  const bool one = w.ndim() == 1;
  const Eigen::Index cols = one ? w.shape(0) : (w.ndim() == 2 ? w.shape(1) : -1);
  if (cols != n3)
    throw std::invalid_argument("rates: expected shape (" + std::to_string(n3) + ",) or (K, " + std::to_string(n3) +
                                ") (3 per IMU: imu0 x y z, imu1 x y z, ...), got " + std::to_string(w.ndim()) +
                                " dimension(s) with " + std::to_string(cols) + " columns");
  const Eigen::Index rows = one ? 1 : w.shape(0);
  const Eigen::Map<const RowMatrix> m(w.data(), rows, n3);
  Eigen::MatrixXd out = (f.M * m.transpose()).transpose();
  out.rowwise() += f.c.transpose();
  if (one) return py::cast(core::Vec3(out.row(0).transpose()));
  return py::cast(out);
}

// Python names the streaming estimators (median_axes, kf_virtual_gyro, bac_online, plug-ins) that
// runs score but cannot run them (Estimator() builds affine maps only).
std::vector<std::string> MethodNames(int n) { return fusion::MethodNames(n); }

// Any estimator by name from the window's evidence: ave, imuK, bac, or a registered one.
LinearFusion Estimator(const std::string& name, const std::vector<GyroCalibration>& calibs,
                       const Eigen::MatrixXd& biases, const Eigen::MatrixXd& mse, const Eigen::MatrixXd& noise_se,
                       int bac_window, double max_condition) {
  const std::vector<core::Vec3> b = BiasesOf(biases, calibs.size());
  const int n = static_cast<int>(calibs.size());
  if (name == "ave") return fusion::MakeAve(calibs, b);
  for (int i = 0; i < n; ++i)
    if (name == "imu" + std::to_string(i)) return fusion::MakeSingle(calibs, b, i);
  fusion::BacOptions opt;
  opt.max_condition = max_condition;
  if (mse.rows() != n || mse.cols() != 3)
    throw std::invalid_argument("estimator '" + name + "': mse: expected shape (" + std::to_string(n) + ", 3)");
  const BacChoice choice = fusion::ChooseBestAxes(mse, calibs, opt);
  if (name == "bac") return fusion::MakeBac(choice, calibs, b);
  for (const auto& e : fusion::RegisteredEstimators())
    if (e.name == name)
      return fusion::MakeRegistered(e, fusion::WindowEvidence{calibs, b, mse, noise_se, bac_window, choice, {}});
  std::string known;
  for (const auto& k : fusion::RegisteredStreamingEstimators())
    if (k.name == name)
      throw std::invalid_argument("estimator '" + name +
                                  "': a streaming estimator, scored by runs; not available here");
  for (const auto& k : MethodNames(n))
    if (k != "oracle" && k != "bac2") known += (known.empty() ? "" : ", ") + k;
  throw std::invalid_argument("estimator '" + name + "': unknown; known for " + std::to_string(n) + " IMUs: " + known);
}

void BindTypes(py::module_& m) {
  py::class_<GyroCalibration>(m, "GyroCalibration", "C (lower triangular, w = C w_meas - b) and R_m_i (IMU into {M})")
      .def(py::init([](const core::Mat3& C, const core::Mat3& R_m_i) {
             GyroCalibration g{C, R_m_i};
             fusion::ValidateCalibration(g, "GyroCalibration");
             return g;
           }),
           py::arg("C") = core::Mat3::Identity(), py::arg("R_m_i") = core::Mat3::Identity())
      .def_readwrite("C", &GyroCalibration::C)
      .def_readwrite("R_m_i", &GyroCalibration::R_m_i);
  py::class_<LinearFusion>(m, "LinearFusion", "An affine rate estimator w_M = M [w_1; ...; w_N] + c")
      .def_readonly("name", &LinearFusion::name)
      .def_property_readonly("M", [](const LinearFusion& f) { return Eigen::MatrixXd(f.M); })
      .def_readonly("c", &LinearFusion::c)
      .def("apply", &Apply, py::arg("rates"),
           "Master-frame rates [rad/s] of measured rates: (3N,) -> (3,) or (K, 3N) -> (K, 3)");
  py::class_<BacChoice>(m, "BacChoice", "BAC's axes: imu_of_axis[alpha] is the IMU whose axis alpha is used")
      .def_property_readonly(
          "imu_of_axis",
          [](const BacChoice& c) { return std::vector<int>(c.imu_of_axis.begin(), c.imu_of_axis.end()); })
      .def_readonly("B", &BacChoice::B)
      .def_readonly("condition", &BacChoice::condition)
      .def_readonly("fallback", &BacChoice::fallback)
      .def_readonly("mse", &BacChoice::mse);
}

void BindEstimators(py::module_& m) {
  m.def(
      "single",
      [](const std::vector<GyroCalibration>& c, const Eigen::MatrixXd& b, int i) {
        return fusion::MakeSingle(c, BiasesOf(b, c.size()), i);
      },
      py::arg("calibs"), py::arg("biases"), py::arg("imu"), "Single IMU i, eq. (11)");
  m.def(
      "ave",
      [](const std::vector<GyroCalibration>& c, const Eigen::MatrixXd& b) {
        return fusion::MakeAve(c, BiasesOf(b, c.size()));
      },
      py::arg("calibs"), py::arg("biases"), "AVE, eq. (12)");
  m.def(
      "choose_best_axes",
      [](const Eigen::MatrixXd& mse, const std::vector<GyroCalibration>& c, double max_condition) {
        fusion::BacOptions o;
        o.max_condition = max_condition;
        return fusion::ChooseBestAxes(mse, c, o);
      },
      py::arg("mse"), py::arg("calibs"), py::arg("max_condition") = 5.0,
      "BAC's choice on an N x 3 window MSE, eqs. (18)-(19)");
  m.def(
      "bac",
      [](const BacChoice& ch, const std::vector<GyroCalibration>& c, const Eigen::MatrixXd& b) {
        return fusion::MakeBac(ch, c, BiasesOf(b, c.size()));
      },
      py::arg("choice"), py::arg("calibs"), py::arg("biases"), "BAC's composed estimator, eq. (24)");
  m.def(
      "weighted_axes",
      [](const Eigen::MatrixXd& w, const std::vector<GyroCalibration>& c, const Eigen::MatrixXd& b,
         const std::string& name) { return fusion::MakeWeightedAxes(w, c, BiasesOf(b, c.size()), name); },
      py::arg("weights"), py::arg("calibs"), py::arg("biases"), py::arg("name") = "weighted",
      "Weighted least squares over all 3N axes (hybrid.h); equal weights give AVE");
  m.def(
      "mse_weighted",
      [](const Eigen::MatrixXd& mse, const std::vector<GyroCalibration>& c, const Eigen::MatrixXd& b, double floor) {
        return fusion::MakeMseWeighted(mse, c, BiasesOf(b, c.size()), floor);
      },
      py::arg("mse"), py::arg("calibs"), py::arg("biases"), py::arg("floor_rad2") = 1e-14, "The mse_weighted hybrid");
  m.def(
      "window_mse_noise_se",
      [](const py::array_t<double>& cov, const std::vector<GyroCalibration>& c) {
        return fusion::WindowMseNoiseSe(RotationsOf(cov, "cov_window"), c);
      },
      py::arg("cov_window"), py::arg("calibs"));
  m.def("pruned_axes", &fusion::PrunedAxes, py::arg("mse"), py::arg("noise_se"), py::arg("choice"), py::arg("z"));
  m.def(
      "window_axis_mse",
      [](const py::array_t<double>& ref, const std::vector<py::array_t<double>>& est,
         const std::vector<GyroCalibration>& c, int p) {
        std::vector<std::vector<core::Mat3>> e;
        for (size_t i = 0; i < est.size(); ++i)
          e.push_back(RotationsOf(est[i], "R_w_m_est[" + std::to_string(i) + "]"));
        return fusion::WindowAxisMse(RotationsOf(ref, "R_w_m_ref"), e, c, p);
      },
      py::arg("R_w_m_ref"), py::arg("R_w_m_est"), py::arg("calibs"), py::arg("p"),
      "BAC's per-axis MSE of each IMU over the last p samples, eq. (18): N x 3");
}

void BindRegistry(py::module_& m) {
  m.def(
      "registered_estimators",
      [] {
        std::vector<std::pair<std::string, std::string>> out;
        for (const auto& e : fusion::RegisteredEstimators()) out.emplace_back(e.name, e.description);
        return out;
      },
      "(name, description) of every registered estimator (hybrids, plug-ins), in name order");
  m.def("method_names", &MethodNames, py::arg("imus"),
        "The method names a run of N IMUs scores: ave, bac, oracle, bac2, imu0.., then the registered ones");
  m.def("estimator", &Estimator, py::arg("name"), py::arg("calibs"), py::arg("biases"),
        py::arg("mse") = Eigen::MatrixXd(), py::arg("noise_se") = Eigen::MatrixXd(),
        py::arg("bac_window") = fusion::kDefaultBacWindow, py::arg("max_condition") = 5.0,
        "Any estimator by name (ave, imuK, bac or a registered one) from a window's evidence (mse: N x 3)");
  m.def(
      "so3_exp", [](const core::Vec3& v) { return core::Exp(v); }, py::arg("phi"));
  m.def(
      "so3_log", [](const core::Mat3& R) { return core::Log(R); }, py::arg("R"));
}

}  // namespace

void BindFusion(py::module_& m) {
  BindTypes(m);
  BindEstimators(m);
  BindRegistry(m);
}

}  // namespace bacsim::python
