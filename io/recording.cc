#include "io/recording.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>

#include "io/atomic_write.h"
#include "io/csv.h"
#include "io/errors.h"
#include "io/h5_util.h"

namespace cms {
namespace {

const char* const kCsvHeader[] = {"time", "f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"};

std::string Shape(const Eigen::MatrixXd& m) {
  return "(" + std::to_string(m.rows()) + ", " + std::to_string(m.cols()) + ")";
}

}  // namespace

Eigen::Matrix<double, 6, 1> Recording::Output(Eigen::Index i) const {
  Eigen::Matrix<double, 6, 1> y;
  y << specific_force.row(i).transpose(), angular_velocity.row(i).transpose();
  return y;
}

bool HasSuffix(const std::string& path, const std::string& suffix) {
  if (path.size() < suffix.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), path.rbegin(), [](char a, char b) {
    return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
  });
}

Recording HoldLastSample(const Recording& r, double seconds) {
  if (!(std::isfinite(seconds) && seconds >= 0.0)) {
    throw InputError("end hold: " + std::to_string(seconds) + " s: expected a finite number >= 0");
  }
  const Eigen::Index n = r.size();
  if (n < 1) throw InputError("end hold: the recording is empty");
  const Eigen::Index extra = static_cast<Eigen::Index>(std::lround(seconds / r.sample_time));
  Recording out = r;
  out.time.resize(n + extra);
  out.specific_force.resize(n + extra, 3);
  out.angular_velocity.resize(n + extra, 3);
  out.time.head(n) = r.time;
  out.specific_force.topRows(n) = r.specific_force;
  out.angular_velocity.topRows(n) = r.angular_velocity;
  for (Eigen::Index i = n; i < n + extra; ++i) {
    out.time(i) = r.time(0) + static_cast<double>(i) * r.sample_time;
    out.specific_force.row(i) = r.specific_force.row(n - 1);
    out.angular_velocity.row(i) = r.angular_velocity.row(n - 1);
  }
  out.numeric_attributes["end_hold"] = static_cast<double>(extra) * r.sample_time;
  return out;
}

void ValidateRecording(const Recording& r, const std::string& where) {
  if (!(std::isfinite(r.sample_time) && r.sample_time > 0.0)) {
    throw InputError(where + ": sample_time must be positive and finite, got " +
                     FormatDouble(r.sample_time));
  }
  const Eigen::Index n = r.time.size();
  if (n < 2) {
    throw InputError(where + ": /time has " + std::to_string(n) +
                     " samples; a recording needs at least 2");
  }
  if (r.specific_force.rows() != n || r.specific_force.cols() != 3) {
    throw InputError(where + ": /specific_force has shape " + Shape(r.specific_force) +
                     ", expected (" + std::to_string(n) + ", 3) (one row per /time sample)");
  }
  if (r.angular_velocity.rows() != n || r.angular_velocity.cols() != 3) {
    throw InputError(where + ": /angular_velocity has shape " + Shape(r.angular_velocity) +
                     ", expected (" + std::to_string(n) + ", 3) (one row per /time sample)");
  }
  const auto check_finite = [&](const char* name, const Eigen::MatrixXd& values, Eigen::Index i) {
    for (Eigen::Index c = 0; c < values.cols(); ++c) {
      if (!std::isfinite(values(i, c))) {
        throw InputError(where + ": " + name + " row " + std::to_string(i) + ", column " +
                         std::to_string(c) + " is not finite (" + FormatDouble(values(i, c)) + ")");
      }
    }
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(r.time(i))) {
      throw InputError(where + ": /time row " + std::to_string(i) + " is not finite (" +
                       FormatDouble(r.time(i)) + ")");
    }
    check_finite("/specific_force", r.specific_force, i);
    check_finite("/angular_velocity", r.angular_velocity, i);
    if (i > 0) {
      const double step = r.time(i) - r.time(i - 1);
      if (!(step > 0.0)) {
        throw InputError(where + ": /time is not increasing at row " + std::to_string(i) + " (" +
                         FormatDouble(r.time(i - 1)) + " then " + FormatDouble(r.time(i)) + ")");
      }
      if (std::abs(step - r.sample_time) > kTimeStepTolerance) {
        throw InputError(where + ": /time step " + FormatDouble(step) + " s at row " +
                         std::to_string(i) + " differs from sample_time " +
                         FormatDouble(r.sample_time) + " s (a recording must be uniformly sampled)");
      }
    }
  }
}

// The checks of ValidateRecording happen here in file terms (dataset, row, column, attribute), in
// the order a user fixes them: what is missing or mis-shaped before what is wrong inside.
Recording ReadRecordingH5(const std::string& path) {
  H5::H5File file = h5::OpenForReading(path);
  Recording r;
  r.time = h5::ReadVector(file, "time", h5::kAnySize, h5::ValueCheck::kFinite);
  const Eigen::Index n = r.time.size();
  if (n < 2) {
    throw InputError(path + ": dataset /time has " + std::to_string(n) +
                     " samples; a recording needs at least 2");
  }
  r.specific_force = h5::ReadMatrix(file, "specific_force", n, 3, h5::ValueCheck::kFinite);
  r.angular_velocity = h5::ReadMatrix(file, "angular_velocity", n, 3, h5::ValueCheck::kFinite);
  r.sample_time = h5::ReadDoubleAttribute(file, "sample_time");
  if (!(std::isfinite(r.sample_time) && r.sample_time > 0.0)) {
    throw InputError(path + ": attribute sample_time must be positive and finite, got " +
                     FormatDouble(r.sample_time));
  }
  h5::ReadAllAttributes(file, &r.numeric_attributes, &r.string_attributes);
  r.numeric_attributes.erase("sample_time");
  ValidateRecording(r, path);
  return r;
}

Recording ReadRecordingCsv(const std::string& path) {
  const CsvColumns csv =
      ReadCsvColumns(path, std::vector<std::string>(std::begin(kCsvHeader), std::end(kCsvHeader)));
  const Eigen::Index n = csv.values.rows();
  Recording r;
  r.time = csv.values.col(0);
  r.specific_force = csv.values.middleCols(1, 3);
  r.angular_velocity = csv.values.middleCols(4, 3);
  for (Eigen::Index i = 1; i < n; ++i) {
    if (!(r.time(i) > r.time(i - 1))) {
      throw InputError(path + ":" + std::to_string(csv.line_numbers[i]) + ": column " +
                       std::to_string(csv.column_numbers[0]) + " ('time'): time is not increasing (" +
                       FormatDouble(r.time(i - 1)) + " then " + FormatDouble(r.time(i)) + ")");
    }
  }
  if (n < 2) {
    throw InputError(path + ": " + std::to_string(n) +
                     " data row(s); a recording needs at least 2 samples");
  }
  r.sample_time = (r.time(n - 1) - r.time(0)) / static_cast<double>(n - 1);
  // Report a non-uniform step with its line.
  for (Eigen::Index i = 1; i < n; ++i) {
    const double step = r.time(i) - r.time(i - 1);
    if (std::abs(step - r.sample_time) > kTimeStepTolerance) {
      throw InputError(path + ":" + std::to_string(csv.line_numbers[i]) + ": column " +
                       std::to_string(csv.column_numbers[0]) + " ('time'): time step " +
                       FormatDouble(step) + " s differs from the mean step " +
                       FormatDouble(r.sample_time) +
                       " s; a recording must be uniformly sampled (import raw logs with --import_csv)");
    }
  }
  ValidateRecording(r, path);
  return r;
}

Recording ReadRecording(const std::string& path) {
  if (HasSuffix(path, ".csv")) return ReadRecordingCsv(path);
  return ReadRecordingH5(path);
}

void WriteRecordingH5(const Recording& r, const std::string& path) {
  ValidateRecording(r, path);
  h5::WriteAtomically(path, [&](H5::H5File& file) {
    h5::WriteVector(file, "time", r.time);
    h5::WriteMatrix(file, "specific_force", r.specific_force);
    h5::WriteMatrix(file, "angular_velocity", r.angular_velocity);
    for (const auto& [name, value] : r.numeric_attributes) h5::WriteAttribute(file, name, value);
    for (const auto& [name, value] : r.string_attributes) h5::WriteAttribute(file, name, value);
    // Written last so that provenance attributes cannot replace it.
    h5::WriteAttribute(file, "sample_time", r.sample_time);
  });
}

void WriteRecordingCsv(const Recording& r, const std::string& path) {
  ValidateRecording(r, path);
  WriteFileAtomically(path, [&](const std::string& tmp_path) {
    std::ofstream out(tmp_path);
    if (!out) throw InputError(path + ": cannot create the file");
    for (size_t k = 0; k < 7; ++k) out << (k ? "," : "") << kCsvHeader[k];
    out << '\n';
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      out << FormatDouble(r.time(i));
      for (int c = 0; c < 3; ++c) out << ',' << FormatDouble(r.specific_force(i, c));
      for (int c = 0; c < 3; ++c) out << ',' << FormatDouble(r.angular_velocity(i, c));
      out << '\n';
    }
    out.close();
    if (!out) throw InputError(path + ": writing failed (disk full?)");
  });
}

void WriteRecording(const Recording& r, const std::string& path) {
  if (HasSuffix(path, ".csv")) {
    WriteRecordingCsv(r, path);
  } else {
    WriteRecordingH5(r, path);
  }
}

}  // namespace cms
