// Conversions between numpy arrays (as Eigen, through pybind11/eigen.h) and the fusion core's
// types, shared by the binding files. Shapes are checked here, with messages naming the argument.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "bacsim/fusion/gyro_model.h"

namespace bacsim::python {

namespace py = pybind11;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// biases: N x 3 (row i = IMU i's bias [rad/s]); n: the calibrations' count.
std::vector<core::Vec3> BiasesOf(const Eigen::MatrixXd& biases, size_t n);
// A stack of K rotations: K x 3 x 3 numpy array.
std::vector<core::Mat3> RotationsOf(const py::array_t<double>& R, const std::string& what);
py::array_t<double> RotationsToArray(const std::vector<core::Mat3>& R);

void BindFusion(py::module_& m);
void BindOnlineBac(py::module_& m);
void BindResults(py::module_& m);
void BindData(py::module_& m);

}  // namespace bacsim::python
