// Recordings from Python: the recording formats (data/recording_source.h) and a recording read
// through them, as dicts of numpy arrays.
#include "bacsim/data/recording_source.h"
#include "convert.h"

namespace bacsim::python {
namespace {

RowMatrix Rows(const std::vector<Eigen::Vector3d>& v) {
  RowMatrix m(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t k = 0; k < v.size(); ++k) m.row(static_cast<Eigen::Index>(k)) = v[k].transpose();
  return m;
}

Eigen::VectorXd Vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

py::dict AttitudeDict(const data::RecordedAttitude& a) {
  py::dict d;
  d["source"] = a.source;
  d["layout"] = a.layout;
  d["file"] = a.file;
  d["t_s"] = Vector(a.t_s);
  d["R_w_m"] = RotationsToArray(a.R_w_m);
  d["summary"] = data::Describe(a.counts);
  return d;
}

py::dict RecordingDict(const data::Recording& r, const std::string& format) {
  py::dict d;
  d["format"] = format;
  d["dir"] = r.dir;
  d["epoch_ns"] = r.epoch_ns;
  py::list imus;
  for (const data::RecordedImu& imu : r.imus) {
    py::dict i;
    i["name"] = imu.name;
    i["file"] = imu.file;
    i["t_s"] = Vector(imu.gyro.t_s);
    i["w"] = Rows(imu.gyro.w);
    i["accel"] = Rows(imu.accel);
    i["rate_hz"] = imu.rate_hz;
    i["summary"] = data::Describe(imu.counts);
    imus.append(i);
  }
  d["imus"] = imus;
  d["reference"] = r.reference.empty() ? py::object(py::none()) : py::object(AttitudeDict(r.reference));
  d["ground_truth"] = r.ground_truth.empty() ? py::object(py::none()) : py::object(AttitudeDict(r.ground_truth));
  d["warnings"] = r.warnings;
  return d;
}

}  // namespace

void BindData(py::module_& m) {
  m.def(
      "recording_formats",
      [] {
        py::list out;
        for (const auto& s : data::RecordingSources()) out.append(py::make_tuple(s->Name(), s->Description()));
        return out;
      },
      "(name, description) of every recording format, in detection order");
  m.def(
      "read_recording",
      [](const std::string& path, const std::string& format) {
        const data::RecordingSource& s = data::RecordingSourceFor(path, format);
        return RecordingDict(s.Read(path), s.Name());
      },
      py::arg("path"), py::arg("format") = data::kAutoFormat,
      "A recording folder read in its format ('auto': by detection): format, epoch_ns, imus (name, t_s, w (K, 3) "
      "[rad/s], accel, rate_hz, summary), reference and ground_truth (t_s, R_w_m (K, 3, 3), or None), warnings");
}

}  // namespace bacsim::python
