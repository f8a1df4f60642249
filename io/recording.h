// Reference inertial signals (Recordings) and their files (docs/formats.md): HDF5 with datasets /time (n),
// /specific_force (n x 3), /angular_velocity (n x 3) and root attribute sample_time; CSV with header
// time,f_x,f_y,f_z,omega_x,omega_y,omega_z. Head frame H (X forward, Y left, Z up), SI units,
// specific force f_H = R^T (g_W - r'') (paper eq. 8): an upright cabin at rest has f_H = (0, 0, -9.81).
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>

namespace cms {

// The rest value of the specific force in the head frame, f0 (docs/model.md).
inline Eigen::Vector3d RestSpecificForce() { return Eigen::Vector3d(0.0, 0.0, -9.81); }

// A reference inertial signal y_hat = [f_H, omega_H] sampled uniformly at sample_time.
struct Recording {
  double sample_time = 0.012;        // [s], ts (docs/model.md)
  Eigen::VectorXd time;              // [s], n, time(i) = time(0) + i * sample_time
  Eigen::MatrixXd specific_force;    // [m/s^2], n x 3, f_H
  Eigen::MatrixXd angular_velocity;  // [rad/s], n x 3, omega_H
  // Provenance, stored as root attributes of the HDF5 file (e.g. "source", "shape", "amplitude").
  // Not carried by CSV.
  std::map<std::string, double> numeric_attributes;
  std::map<std::string, std::string> string_attributes;

  Eigen::Index size() const { return time.size(); }
  // Row i as y = [f_H; omega_H] (6).
  Eigen::Matrix<double, 6, 1> Output(Eigen::Index i) const;
};

// Checks that `recording` is consistent: sample_time > 0 and finite, n >= 2, matching sizes
// (n, n x 3, n x 3), all values finite, time uniform at sample_time (within kTimeStepTolerance).
// Throws InputError whose message starts with `where` (usually the file name).
void ValidateRecording(const Recording& recording, const std::string& where);

// Allowed deviation of a time step from sample_time: 1 microsecond, the resolution of CSV files
// that print time with 6 decimals.
constexpr double kTimeStepTolerance = 1e-6;

// Reads a Recording from .h5/.hdf5 or .csv (docs/formats.md: datasets and header; sample_time is the
// mean time step). Validates it. Throws InputError naming the file (and line/column for CSV).
Recording ReadRecording(const std::string& path);
Recording ReadRecordingH5(const std::string& path);
Recording ReadRecordingCsv(const std::string& path);

// Validates and writes atomically; .csv writes CSV, anything else HDF5. Throws InputError.
void WriteRecording(const Recording& recording, const std::string& path);
void WriteRecordingH5(const Recording& recording, const std::string& path);
void WriteRecordingCsv(const Recording& recording, const std::string& path);

// The recording followed by `seconds` more of its last sample held (rounded to whole samples): what a
// controller that holds the last reference sample beyond the end (online/closed_loop.h) assumes follows.
// An offline optimum of the held recording, compared over the original samples, does not profit from
// knowing that the signal ends, which the optimum of the recording itself does (docs/gap.md, "The
// recording's end"). The attribute "end_hold" records the seconds added. Throws InputError if
// `seconds` is negative or not finite.
Recording HoldLastSample(const Recording& recording, double seconds);

// True if `path` ends with `suffix` ignoring ASCII case.
bool HasSuffix(const std::string& path, const std::string& suffix);

}  // namespace cms
