// Online BAC (fusion/online_bac.h) as a Python class: samples and reference frames one at a time,
// or many IMU samples in one call.
#include "bacsim/fusion/online_bac.h"
#include "convert.h"

namespace bacsim::python {
namespace {

fusion::RateHold HoldOf(const std::string& hold) {
  for (fusion::RateHold h : fusion::kRateHolds)
    if (hold == fusion::ToString(h)) return h;
  throw std::invalid_argument("hold: '" + hold + "' is not linear or zero_order");
}

fusion::OnlineBac MakeOnlineBac(const std::vector<fusion::GyroCalibration>& calibs, const Eigen::MatrixXd& biases,
                                int bac_window, double max_condition, double tracking_gain, const std::string& hold,
                                double max_reference_delay_s) {
  fusion::OnlineBacOptions o;
  o.bac_window = bac_window;
  o.bac.max_condition = max_condition;
  o.tracking_gain = tracking_gain;
  o.hold = HoldOf(hold);
  o.max_reference_delay_s = max_reference_delay_s;
  return fusion::OnlineBac(calibs, BiasesOf(biases, calibs.size()), o);
}

// Rows of rates at times t: (K,) and (K, 3N).
void AddImus(fusion::OnlineBac& b, const std::vector<double>& t, const RowMatrix& w) {
  if (w.rows() != static_cast<Eigen::Index>(t.size()) || w.cols() != 3 * b.NumImus())
    throw std::invalid_argument("add_imus: expected rates of shape (" + std::to_string(t.size()) + ", " +
                                std::to_string(3 * b.NumImus()) + ") for " + std::to_string(t.size()) + " times");
  for (size_t k = 0; k < t.size(); ++k) b.AddImu(t[k], w.row(static_cast<Eigen::Index>(k)).transpose());
}

}  // namespace

void BindOnlineBac(py::module_& m) {
  py::class_<fusion::OnlineBac>(m, "OnlineBac", "BAC as a streaming estimator (fusion/online_bac.h)")
      .def(py::init(&MakeOnlineBac), py::arg("calibs"), py::arg("biases"),
           py::arg("bac_window") = fusion::kDefaultBacWindow, py::arg("max_condition") = 5.0,
           py::arg("tracking_gain") = 1.0, py::arg("hold") = "linear", py::arg("max_reference_delay_s") = 1.0)
      .def(
          "add_imu", [](fusion::OnlineBac& b, double t, const Eigen::VectorXd& w) { b.AddImu(t, w); }, py::arg("t_s"),
          py::arg("w_stack"), "One synchronised sample [w_1; ...; w_N] (3N,) [rad/s] at t_s")
      .def("add_imus", &AddImus, py::arg("t_s"), py::arg("rates"), "Samples (K,) times and (K, 3N) rates")
      .def("add_reference", &fusion::OnlineBac::AddReference, py::arg("t_s"), py::arg("R_w_m"),
           "A reference orientation of {M} at t_s (IMU clock)")
      .def_property_readonly("imus", &fusion::OnlineBac::NumImus)
      .def_property_readonly("frames_seen", &fusion::OnlineBac::FramesSeen)
      .def_property_readonly("errors_in_window", &fusion::OnlineBac::ErrorsInWindow)
      .def_property_readonly("window_full", &fusion::OnlineBac::WindowFull)
      .def_property_readonly("has_choice", &fusion::OnlineBac::HasChoice)
      .def_property_readonly("choice", &fusion::OnlineBac::Choice)
      .def_property_readonly("fusion", &fusion::OnlineBac::Fusion)
      .def("window_mse", &fusion::OnlineBac::WindowMse, "The window's per-axis MSE, N x 3")
      .def("rate", &fusion::OnlineBac::Rate, "The fused Master rate at the last sample [rad/s]")
      .def("orientation", &fusion::OnlineBac::Orientation, "The fused orientation at the last sample")
      .def_property_readonly("last_imu_time", &fusion::OnlineBac::LastImuTime);
}

}  // namespace bacsim::python
