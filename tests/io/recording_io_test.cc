// Recordings and Trajectories in HDF5 and CSV (docs/formats.md): round trips, dataset names, validation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io/errors.h"
#include "io/h5_util.h"
#include "io/recording.h"
#include "io/trajectory.h"
#include "tests/io/test_files.h"

namespace cms {
namespace {

using testing_io::Contains;
using testing_io::FileExists;
using testing_io::ScratchPath;
using testing_io::WriteText;

Recording RandomRecording(int n, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> uniform(-5.0, 5.0);
  Recording r;
  r.sample_time = 0.012;
  r.time.resize(n);
  r.specific_force.resize(n, 3);
  r.angular_velocity.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    r.time(i) = i * 0.012;
    for (int c = 0; c < 3; ++c) {
      r.specific_force(i, c) = uniform(random);
      r.angular_velocity(i, c) = uniform(random) / 10;
    }
  }
  return r;
}

Trajectory RandomTrajectory(int n, bool closed_loop, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const auto fill = [&](Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd m(rows, cols);
    for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = uniform(random);
    return m;
  };
  Trajectory t;
  t.model = "AM";
  t.stage_time = 0.048;
  t.status = "solved";
  t.objective = 12.5;
  t.time = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * 0.048);
  t.q = fill(n, 8);
  t.v = fill(n, 8);
  t.u = fill(n, 8);
  t.y_reference = fill(n, 6);
  t.y_model = fill(n, 6);
  if (closed_loop) {
    t.y_measured = fill(n, 6);
    t.timing_preparation = fill(n, 1).col(0).cwiseAbs();
    t.timing_feedback = fill(n, 1).col(0).cwiseAbs();
  }
  t.numeric_attributes["iterations"] = 17;
  t.string_attributes["solver"] = "ipopt";
  return t;
}

TEST(RecordingIo, HoldLastSampleKeepsTheRecordingAndRepeatsItsLastRow) {
  const Recording r = RandomRecording(50, 7);
  const Recording held = HoldLastSample(r, 0.5);  // 0.5 s = 41.67 samples: 42
  ASSERT_EQ(held.size(), 50 + 42);
  ValidateRecording(held, "held");  // uniform time, finite, matching sizes
  EXPECT_EQ(held.specific_force.topRows(50), r.specific_force);
  EXPECT_EQ(held.angular_velocity.topRows(50), r.angular_velocity);
  for (int i = 50; i < held.size(); ++i) {
    EXPECT_EQ(held.specific_force.row(i), r.specific_force.row(49)) << i;
    EXPECT_EQ(held.angular_velocity.row(i), r.angular_velocity.row(49)) << i;
  }
  EXPECT_DOUBLE_EQ(held.numeric_attributes.at("end_hold"), 42 * 0.012);
  EXPECT_EQ(HoldLastSample(r, 0.0).size(), 50);
  EXPECT_THROW(HoldLastSample(r, -1.0), InputError);
  EXPECT_THROW(HoldLastSample(r, std::nan("")), InputError);
}

TEST(RecordingIo, HdfRoundTripIsExactAndUsesSpecNames) {
  Recording r = RandomRecording(50, 1);
  r.string_attributes["source"] = "unit test";
  const std::string path = ScratchPath("rec.h5");
  WriteRecording(r, path);
  const Recording back = ReadRecording(path);
  EXPECT_EQ(back.time, r.time);
  EXPECT_EQ(back.specific_force, r.specific_force);
  EXPECT_EQ(back.angular_velocity, r.angular_velocity);
  EXPECT_EQ(back.sample_time, r.sample_time);
  EXPECT_EQ(back.string_attributes.at("source"), "unit test");
  // The names other tools read (docs/formats.md).
  H5::H5File file = h5::OpenForReading(path);
  EXPECT_EQ(h5::ReadVector(file, "/time").size(), 50);
  EXPECT_EQ(h5::ReadMatrix(file, "/specific_force", 50, 3).row(7), r.specific_force.row(7));
  EXPECT_EQ(h5::ReadMatrix(file, "/angular_velocity", 50, 3).row(9), r.angular_velocity.row(9));
  EXPECT_EQ(h5::ReadDoubleAttribute(file, "sample_time"), 0.012);
  std::remove(path.c_str());
}

TEST(RecordingIo, CsvRoundTripIsExact) {
  const Recording r = RandomRecording(40, 2);
  const std::string path = ScratchPath("rec.csv");
  WriteRecording(r, path);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "time,f_x,f_y,f_z,omega_x,omega_y,omega_z");
  const Recording back = ReadRecording(path);
  // Shortest round-trip formatting: the values come back bit for bit.
  EXPECT_EQ(back.specific_force, r.specific_force);
  EXPECT_EQ(back.angular_velocity, r.angular_velocity);
  EXPECT_EQ(back.time, r.time);
  EXPECT_NEAR(back.sample_time, 0.012, 1e-15);
  std::remove(path.c_str());
}

TEST(RecordingIo, WriteRejectsInconsistentRecordingAndLeavesNoFile) {
  Recording r = RandomRecording(10, 3);
  r.angular_velocity.conservativeResize(9, 3);
  const std::string path = ScratchPath("bad.h5");
  EXPECT_THROW(WriteRecording(r, path), InputError);
  EXPECT_FALSE(FileExists(path));
  r = RandomRecording(10, 3);
  r.specific_force(4, 1) = NAN;
  EXPECT_THROW(WriteRecording(r, ScratchPath("bad.csv")), InputError);
  EXPECT_FALSE(FileExists(ScratchPath("bad.csv")));
  r = RandomRecording(10, 3);
  r.time(5) += 0.003;  // not uniform
  EXPECT_THROW(WriteRecording(r, path), InputError);
}

TEST(RecordingIo, ReadRejectsMissingDatasetsAndWrongShapes) {
  const std::string missing = ScratchPath("missing.h5");
  h5::WriteAtomically(missing, [](H5::H5File& file) {
    h5::WriteVector(file, "time", Eigen::VectorXd::LinSpaced(5, 0, 0.048));
    h5::WriteMatrix(file, "specific_force", Eigen::MatrixXd::Zero(5, 3));
    h5::WriteAttribute(file, "sample_time", 0.012);
  });
  try {
    ReadRecording(missing);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(Contains(e.what(), missing));
    EXPECT_TRUE(Contains(e.what(), "angular_velocity"));
  }
  const std::string wrong = ScratchPath("wrong.h5");
  h5::WriteAtomically(wrong, [](H5::H5File& file) {
    h5::WriteVector(file, "time", Eigen::VectorXd::LinSpaced(5, 0, 0.048));
    h5::WriteMatrix(file, "specific_force", Eigen::MatrixXd::Zero(5, 2));
    h5::WriteMatrix(file, "angular_velocity", Eigen::MatrixXd::Zero(5, 3));
    h5::WriteAttribute(file, "sample_time", 0.012);
  });
  try {
    ReadRecording(wrong);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(Contains(e.what(), "specific_force"));
    EXPECT_TRUE(Contains(e.what(), "(5, 2)"));
  }
  const std::string text = WriteText("not_hdf5.h5", "time,f_x\n");
  EXPECT_THROW(ReadRecording(text), InputError);
  std::remove(missing.c_str());
  std::remove(wrong.c_str());
  std::remove(text.c_str());
}

TEST(RecordingIo, CsvErrorsNameLineAndColumn) {
  const std::string header = "time,f_x,f_y,f_z,omega_x,omega_y,omega_z\n";
  const struct {
    const char* name;
    std::string text;
    std::vector<std::string> parts;
  } cases[] = {
      {"empty.csv", "", {"empty"}},
      {"nodata.csv", header, {"no data rows"}},
      {"nocol.csv", "time,f_x,f_y,f_z,omega_x,omega_y\n0,0,0,0,0,0\n", {":1:", "omega_z"}},
      {"text.csv", header + "0,0,0,-9.81,0,0,0\n0.012,0,abc,-9.81,0,0,0\n", {":3:", "column 3", "'f_y'", "abc"}},
      {"nan.csv", header + "0,0,0,-9.81,0,0,0\n0.012,0,0,-9.81,nan,0,0\n", {":3:", "column 5", "not finite"}},
      {"inf.csv", header + "0,0,0,-9.81,0,0,0\n0.012,0,0,-9.81,0,0,-inf\n", {":3:", "column 7"}},
      {"time.csv", header + "0,0,0,-9.81,0,0,0\n0.012,0,0,-9.81,0,0,0\n0.012,0,0,-9.81,0,0,0\n", {":4:", "not increasing"}},
      {"short.csv", header + "0,0,0,-9.81,0,0,0\n0.012,0,0,-9.81,0,0\n", {":3:", "6 fields"}},
  };
  for (const auto& c : cases) {
    const std::string path = WriteText(c.name, c.text);
    try {
      ReadRecording(path);
      ADD_FAILURE() << c.name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_TRUE(Contains(e.what(), path)) << c.name;
      for (const std::string& part : c.parts) EXPECT_TRUE(Contains(e.what(), part)) << c.name;
    }
    std::remove(path.c_str());
  }
  EXPECT_THROW(ReadRecording(ScratchPath("does_not_exist.csv")), InputError);
}

TEST(TrajectoryIo, RoundTripsWithAndWithoutClosedLoopData) {
  for (bool closed_loop : {false, true}) {
    const Trajectory t = RandomTrajectory(30, closed_loop, 5);
    const std::string path = ScratchPath(closed_loop ? "cl.h5" : "ol.h5");
    WriteTrajectory(t, path);
    const Trajectory back = ReadTrajectory(path);
    EXPECT_EQ(back.model, "AM");
    EXPECT_EQ(back.stage_time, 0.048);
    EXPECT_EQ(back.status, "solved");
    EXPECT_EQ(back.objective, 12.5);
    EXPECT_EQ(back.time, t.time);
    EXPECT_EQ(back.q, t.q);
    EXPECT_EQ(back.v, t.v);
    EXPECT_EQ(back.u, t.u);
    EXPECT_EQ(back.y_reference, t.y_reference);
    EXPECT_EQ(back.y_model, t.y_model);
    EXPECT_EQ(back.y_measured.rows(), closed_loop ? 30 : 0);
    if (closed_loop) {
      EXPECT_EQ(back.y_measured, t.y_measured);
      EXPECT_EQ(back.timing_preparation, t.timing_preparation);
      EXPECT_EQ(back.timing_feedback, t.timing_feedback);
    }
    EXPECT_EQ(back.numeric_attributes.at("iterations"), 17.0);
    EXPECT_EQ(back.string_attributes.at("solver"), "ipopt");
    EXPECT_EQ(back.numeric_attributes.count("objective"), 0u);
    H5::H5File file = h5::OpenForReading(path);
    EXPECT_EQ(h5::HasDataset(file, "timing/preparation"), closed_loop);
    EXPECT_EQ(h5::HasDataset(file, "y_measured"), closed_loop);
    std::remove(path.c_str());
  }
}

TEST(TrajectoryIo, WriteValidatesShapesAndModel) {
  const std::string path = ScratchPath("badtraj.h5");
  Trajectory t = RandomTrajectory(10, true, 6);
  t.u.conservativeResize(10, 7);
  EXPECT_THROW(WriteTrajectory(t, path), InputError);
  t = RandomTrajectory(10, true, 6);
  t.model = "XM";
  EXPECT_THROW(WriteTrajectory(t, path), InputError);
  t = RandomTrajectory(10, true, 6);
  t.timing_feedback.resize(0);
  EXPECT_THROW(WriteTrajectory(t, path), InputError);
  t = RandomTrajectory(10, false, 6);
  t.numeric_attributes["stage_time"] = 1.0;
  EXPECT_THROW(WriteTrajectory(t, path), InputError);
  EXPECT_FALSE(FileExists(path));
  // A recording file is not a trajectory.
  const std::string recording = ScratchPath("not_traj.h5");
  WriteRecording(RandomRecording(10, 7), recording);
  try {
    ReadTrajectory(recording);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(Contains(e.what(), recording));
  }
  std::remove(recording.c_str());
}

}  // namespace
}  // namespace cms
