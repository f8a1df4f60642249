// Runs the real cms_signal binary: every kind of bad input exits with code 2 and a message naming
// the problem; the good paths write files that read back.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "io/h5_util.h"
#include "io/recording.h"
#include "tests/common/run_command.h"
#include "tests/io/test_files.h"

#ifndef CMS_SIGNAL_BIN
#error "CMS_SIGNAL_BIN must be defined by tests/io/CMakeLists.txt"
#endif

namespace cms {
namespace {

using testing_io::Contains;
using testing_io::FileExists;
using testing_io::ScratchPath;
using testing_io::WriteText;

using RunResult = cms::testing::CommandResult;

RunResult RunCmsSignal(const std::string& arguments) {
  return cms::testing::RunProgram(CMS_SIGNAL_BIN, arguments);
}

// Expects exit code 2 and every `part` in the message, and that `out` (if given) was not written.
void ExpectBadInput(const std::string& arguments, const std::vector<std::string>& parts,
                    const std::string& out = "") {
  const RunResult r = RunCmsSignal(arguments);
  EXPECT_EQ(r.exit_code, 2) << arguments << "\n" << r.output;
  for (const std::string& part : parts) EXPECT_TRUE(Contains(r.output, part)) << arguments;
  if (!out.empty()) {
    EXPECT_FALSE(FileExists(out)) << out;
  }
}

const std::string kHeader = "t_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z\n";
const std::string kRows = "0,0,0,-9.81,0,0,0\n0.0096,0,0,-9.81,0,0,0\n";

TEST(CmsSignalCli, WritesSyntheticSignalInBothFormats) {
  const std::string h5 = ScratchPath("cli_doublet.h5"), csv = ScratchPath("cli_doublet.csv");
  RunResult r = RunCmsSignal("--shape=doublet --channel=f_y --amplitude=4 --duration=1 --out=" + h5);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCmsSignal("--shape=doublet --channel=f_y --amplitude=4 --duration=1 --lead_in=1 --tail=1 --out=" + csv);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Recording a = ReadRecording(h5), b = ReadRecording(csv);
  EXPECT_EQ(a.size(), 751);  // 3 + 1 + 5 s at 12 ms
  EXPECT_EQ(b.size(), 251);  // 1 + 1 + 1 s
  EXPECT_GT(a.specific_force.col(1).maxCoeff(), 3.5);
  EXPECT_LT(a.specific_force.col(1).minCoeff(), -3.5);
  std::remove(h5.c_str());
  std::remove(csv.c_str());
}

TEST(CmsSignalCli, WritesTheBatteryOfFortyEightFiles) {
  const std::string dir = ScratchPath("battery");
  const RunResult r = RunCmsSignal("--battery --out_dir=" + dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) count += entry.path().extension() == ".h5";
  EXPECT_EQ(count, 48);
  const Recording f = ReadRecording(dir + "/omega_z_triangle_doublet_A1_D3.h5");
  EXPECT_NEAR(f.angular_velocity.col(2).maxCoeff(), 1.0, 0.05);
  std::filesystem::remove_all(dir);
}

TEST(CmsSignalCli, ImportsTheBundledRecordingByDefaultColumns) {
  const std::string out = ScratchPath("cli_city.h5");
  const RunResult r = RunCmsSignal("--import_csv=" + std::string(CMS_SOURCE_DATA_DIR) +
                          "/comma2k19_city_60s_imu.csv --frame=frd --kind=accelerometer --out=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadRecording(out).size(), 5000);
  const std::string csv = ScratchPath("cli_city.csv");
  ASSERT_EQ(RunCmsSignal("--convert=" + out + " --out=" + csv).exit_code, 0);
  EXPECT_EQ(ReadRecording(csv).specific_force, ReadRecording(out).specific_force);
  std::remove(out.c_str());
  std::remove(csv.c_str());
}

TEST(CmsSignalCli, BadCsvInputExitsWithTwoAndNamesFileLineColumn) {
  const std::string out = ScratchPath("cli_never.h5");
  const std::string missing = ScratchPath("cli_missing.csv");
  ExpectBadInput("--import_csv=" + missing + " --out=" + out, {missing, "cannot open"}, out);
  const std::string empty = WriteText("cli_empty.csv", "");
  ExpectBadInput("--import_csv=" + empty + " --out=" + out, {empty, "empty"}, out);
  const std::string nocol = WriteText("cli_nocol.csv", "t_s,acc_x,acc_y,acc_z,gyro_x,gyro_y\n0,0,0,0,0,0\n");
  ExpectBadInput("--import_csv=" + nocol + " --out=" + out, {nocol + ":1:", "gyro_z"}, out);
  ExpectBadInput("--import_csv=" + nocol + " --gyro_z_column=yaw --out=" + out, {"'yaw'"}, out);
  const std::string text = WriteText("cli_text.csv", kHeader + kRows + "0.02,0,zero,-9.81,0,0,0\n");
  ExpectBadInput("--import_csv=" + text + " --out=" + out, {text + ":4:", "column 3", "'acc_y'", "zero"}, out);
  const std::string nan = WriteText("cli_nan.csv", kHeader + kRows + "0.02,nan,0,-9.81,0,0,0\n");
  ExpectBadInput("--import_csv=" + nan + " --out=" + out, {nan + ":4:", "column 2", "not finite"}, out);
  const std::string inf = WriteText("cli_inf.csv", kHeader + kRows + "0.02,0,0,-9.81,0,0,inf\n");
  ExpectBadInput("--import_csv=" + inf + " --out=" + out, {inf + ":4:", "column 7", "not finite"}, out);
  const std::string back = WriteText("cli_time.csv", kHeader + kRows + "0.005,0,0,-9.81,0,0,0\n");
  ExpectBadInput("--import_csv=" + back + " --out=" + out, {back + ":4:", "column 1", "not increasing"}, out);
  // 30 ms of log: 3 samples at 12 ms, fewer than one 4-sample stage.
  const std::string brief = WriteText("cli_brief.csv", kHeader + kRows + "0.0192,0,0,-9.81,0,0,0\n0.03,0,0,-9.81,0,0,0\n");
  ExpectBadInput("--import_csv=" + brief + " --out=" + out, {brief, "fewer than one MPC stage"}, out);
  for (const std::string& p : {empty, nocol, text, nan, inf, back, brief}) std::remove(p.c_str());
}

TEST(CmsSignalCli, BadHdfInputExitsWithTwo) {
  const std::string out = ScratchPath("cli_never.csv");
  const std::string missing_dataset = ScratchPath("cli_nodata.h5");
  h5::WriteAtomically(missing_dataset, [](H5::H5File& file) {
    h5::WriteVector(file, "time", Eigen::VectorXd::LinSpaced(10, 0, 0.108));
    h5::WriteAttribute(file, "sample_time", 0.012);
  });
  ExpectBadInput("--convert=" + missing_dataset + " --out=" + out,
                 {missing_dataset, "/specific_force", "missing"}, out);
  const std::string wrong_shape = ScratchPath("cli_shape.h5");
  h5::WriteAtomically(wrong_shape, [](H5::H5File& file) {
    h5::WriteVector(file, "time", Eigen::VectorXd::LinSpaced(10, 0, 0.108));
    h5::WriteMatrix(file, "specific_force", Eigen::MatrixXd::Zero(10, 3));
    h5::WriteMatrix(file, "angular_velocity", Eigen::MatrixXd::Zero(3, 10));
    h5::WriteAttribute(file, "sample_time", 0.012);
  });
  ExpectBadInput("--convert=" + wrong_shape + " --out=" + out,
                 {wrong_shape, "/angular_velocity", "(3, 10)", "expected (10, 3)"}, out);
  const std::string not_hdf = WriteText("cli_not.h5", "hello\n");
  ExpectBadInput("--convert=" + not_hdf + " --out=" + out, {not_hdf, "not an HDF5 file"}, out);
  const std::string brief = ScratchPath("cli_brief.h5");
  h5::WriteAtomically(brief, [](H5::H5File& file) {
    h5::WriteVector(file, "time", Eigen::VectorXd::LinSpaced(3, 0, 0.024));
    h5::WriteMatrix(file, "specific_force", Eigen::MatrixXd::Zero(3, 3));
    h5::WriteMatrix(file, "angular_velocity", Eigen::MatrixXd::Zero(3, 3));
    h5::WriteAttribute(file, "sample_time", 0.012);
  });
  ExpectBadInput("--convert=" + brief + " --out=" + out, {brief, "fewer than one MPC stage"}, out);
  ExpectBadInput("--convert=" + ScratchPath("cli_absent.h5") + " --out=" + out, {"no such file"}, out);
  for (const std::string& p : {missing_dataset, wrong_shape, not_hdf, brief}) std::remove(p.c_str());
}

TEST(CmsSignalCli, UnknownFlagValuesExitWithTwo) {
  const std::string out = ScratchPath("cli_flag.h5");
  const std::string ok = "--channel=f_x --amplitude=1 --duration=1 --out=" + out;
  ExpectBadInput("--shape=square " + ok, {"--shape", "'square'"}, out);
  ExpectBadInput("--shape=pulse --channel=f_w --amplitude=1 --duration=1 --out=" + out, {"--channel", "'f_w'"}, out);
  ExpectBadInput("--shape=pulse --channel=f_x --amplitude=big --duration=1 --out=" + out, {"--amplitude", "'big'"}, out);
  ExpectBadInput("--shape=pulse --channel=f_x --amplitude=nan --duration=1 --out=" + out, {"--amplitude"}, out);
  ExpectBadInput("--shape=pulse --channel=f_x --duration=1 --out=" + out, {"missing --amplitude"}, out);
  ExpectBadInput("--shape=pulse --channel=f_x --amplitude=1 --duration=0.001 --out=" + out, {"--duration"}, out);
  ExpectBadInput("--shape=pulse " + ok + " --colour=red", {"unknown flag --colour"}, out);
  ExpectBadInput("--shape=pulse --channel=f_x --amplitude=1 --duration=1 --out=" + ScratchPath("x.txt"), {".txt"});
  ExpectBadInput("--shape=pulse --channel=f_x --amplitude=1 --duration=1 --out=/nonexistent_cms_dir/x.h5",
                 {"/nonexistent_cms_dir", "does not exist"});
  const std::string log = WriteText("cli_ok.csv", kHeader + kRows);
  ExpectBadInput("--import_csv=" + log + " --frame=ned --out=" + out, {"--frame", "'ned'"}, out);
  ExpectBadInput("--import_csv=" + log + " --kind=gravity --out=" + out, {"--kind", "'gravity'"}, out);
  ExpectBadInput("--battery --out_dir=" + ScratchPath("b") + " --format=xml", {"--format", "'xml'"});
  ExpectBadInput("", {"exactly one of"});
  ExpectBadInput("--battery --shape=pulse --out_dir=x", {"exactly one of"});
  std::remove(log.c_str());
}

}  // namespace
}  // namespace cms
