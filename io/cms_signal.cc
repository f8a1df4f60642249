// cms_signal: writes reference signals (docs/formats.md): one synthetic test signal, the paper's whole
// battery, the identification excitation, an imported IMU log, or a recording converted between HDF5 and CSV.
// Exit codes (io/cli.h): 0 success, 2 bad input (the message names the flag or file, and line/column for
// CSV), 1 the job failed otherwise (an unexpected error).
#include <gflags/gflags.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "io/cli.h"
#include "io/csv.h"
#include "io/data_paths.h"
#include "io/errors.h"
#include "io/imu_import.h"
#include "io/recording.h"
#include "io/synthetic.h"

DEFINE_string(shape, "", "Synthetic signal: pulse | doublet | triangle | triangle_doublet");
DEFINE_string(channel, "", "Channel of the synthetic signal: f_x | f_y | f_z | omega_x | omega_y | omega_z");
DEFINE_double(amplitude, NAN, "Amplitude A of the synthetic signal [m/s^2 or rad/s]");
DEFINE_double(duration, NAN, "Duration D of the whole synthetic signal [s]");
DEFINE_double(lead_in, 3.0, "Time at rest before the signal [s]");
DEFINE_double(tail, 5.0, "Time at rest after the signal [s]");
DEFINE_bool(battery, false, "Write the paper's 48 synthetic test signals into --out_dir");
DEFINE_bool(excitation, false,
            "Write the identification excitation to --out: doublets on f_x, f_y, f_z in turn "
            "(--excitation_scale times the paper's A, --duration D default 1 s, --gap apart; "
            "docs/identification.md)");
DEFINE_double(excitation_scale, 1.0, "Amplitude of --excitation as a multiple of the paper's A");
DEFINE_double(gap, 3.0, "Rest between the doublets of --excitation [s]");
DEFINE_string(out_dir, "", "Folder for --battery (created if missing)");
DEFINE_string(format, "h5", "File format of --battery: h5 | csv");
DEFINE_string(import_csv, "", "IMU log (CSV with named columns) to import as a head-frame reference");
DEFINE_string(frame, "frd", "Device frame of the IMU log: frd (x fwd, y right, z down) | flu");
DEFINE_string(kind, "accelerometer",
              "What the acceleration columns hold: accelerometer (r'' - g) | specific_force (g - r'')");
DEFINE_string(time_column, "t_s", "Time column of the IMU log [s]");
DEFINE_string(acc_x_column, "acc_x", "Acceleration x column [m/s^2]");
DEFINE_string(acc_y_column, "acc_y", "Acceleration y column [m/s^2]");
DEFINE_string(acc_z_column, "acc_z", "Acceleration z column [m/s^2]");
DEFINE_string(gyro_x_column, "gyro_x", "Angular rate x column [rad/s]");
DEFINE_string(gyro_y_column, "gyro_y", "Angular rate y column [rad/s]");
DEFINE_string(gyro_z_column, "gyro_z", "Angular rate z column [rad/s]");
DEFINE_bool(bundled, false, "Import the bundled real recording (data/comma2k19_city_60s_imu.csv)");
DEFINE_string(convert, "", "Recording (.h5 or .csv) to check and write to --out in the other format");
DEFINE_string(out, "", "Output file: .h5 (HDF5) or .csv");
DEFINE_double(sample_time, 0.012, "Sample time ts of the output [s]");
DEFINE_int32(stage_steps, 4, "Samples per MPC stage m; a shorter output is rejected");
DEFINE_double(cutoff_frequency, 5.0, "Zero-lag low-pass cut-off [Hz]; 0 disables the filter");

namespace cms {
namespace {

constexpr int kExitBadInput = cli::kExitBadInput;

void CheckOutputName(const std::string& path, const char* flag) {
  if (path.empty()) throw InputError(std::string("missing ") + flag + "=FILE.h5 or FILE.csv");
  if (!HasSuffix(path, ".h5") && !HasSuffix(path, ".hdf5") && !HasSuffix(path, ".csv")) {
    throw InputError(std::string(flag) + "=" + path + ": the name must end in .h5, .hdf5 or .csv");
  }
}

void CheckStage(const Recording& r, const std::string& where) {
  if (r.size() < FLAGS_stage_steps) {
    throw InputError(where + ": " + std::to_string(r.size()) +
                     " samples, fewer than one MPC stage (" + std::to_string(FLAGS_stage_steps) +
                     " samples of " + FormatDouble(r.sample_time) + " s)");
  }
}

void Report(const Recording& r, const std::string& path) {
  std::cout << "wrote " << path << ": " << r.size() << " samples at ts = " << FormatDouble(r.sample_time)
            << " s, " << FormatDouble(r.time(r.size() - 1) - r.time(0)) << " s\n";
}

int Run() {
  if (FLAGS_stage_steps < 1) throw InputError("--stage_steps must be >= 1");
  if (!(FLAGS_sample_time > 0.0)) throw InputError("--sample_time must be positive");
  const int modes = (!FLAGS_shape.empty()) + FLAGS_battery + FLAGS_excitation +
                    (!FLAGS_import_csv.empty() || FLAGS_bundled) + (!FLAGS_convert.empty());
  if (modes != 1) {
    throw InputError("give exactly one of --shape=..., --battery, --excitation, --import_csv=FILE (or "
                     "--bundled), --convert=FILE (see --help)");
  }
  if (FLAGS_excitation) {
    ExcitationOptions options;
    options.scale = FLAGS_excitation_scale;
    if (std::isfinite(FLAGS_duration)) options.duration = FLAGS_duration;
    options.gap = FLAGS_gap;
    options.lead_in = FLAGS_lead_in;
    options.tail = FLAGS_tail;
    options.sample_time = FLAGS_sample_time;
    options.cutoff_frequency = FLAGS_cutoff_frequency;
    CheckOutputName(FLAGS_out, "--out");
    const Recording r = MakeExcitationSignal(options);
    CheckStage(r, "--excitation");
    WriteRecording(r, FLAGS_out);
    Report(r, FLAGS_out);
    return 0;
  }
  if (!FLAGS_shape.empty()) {
    SyntheticSignalOptions options;
    options.shape = ParseSignalShape(FLAGS_shape);
    if (FLAGS_channel.empty()) throw InputError("missing --channel=f_x|f_y|f_z|omega_x|omega_y|omega_z");
    options.channel = ParseSignalChannel(FLAGS_channel);
    if (!std::isfinite(FLAGS_amplitude)) throw InputError("missing --amplitude=A");
    if (!std::isfinite(FLAGS_duration)) throw InputError("missing --duration=D (seconds)");
    const bool shape_is_angular = options.shape == SignalShape::kTriangle ||
                                  options.shape == SignalShape::kTriangleDoublet;
    const bool channel_is_angular = static_cast<int>(options.channel) >= 3;
    if (shape_is_angular != channel_is_angular) {
      std::cerr << "cms_signal: note: the paper uses " << (channel_is_angular ? "triangle shapes" : "square shapes")
                << " on " << FLAGS_channel << "\n";
    }
    options.amplitude = FLAGS_amplitude;
    options.duration = FLAGS_duration;
    options.lead_in = FLAGS_lead_in;
    options.tail = FLAGS_tail;
    options.sample_time = FLAGS_sample_time;
    options.cutoff_frequency = FLAGS_cutoff_frequency;
    CheckOutputName(FLAGS_out, "--out");
    const Recording r = MakeSyntheticSignal(options);
    CheckStage(r, "--shape");
    WriteRecording(r, FLAGS_out);
    Report(r, FLAGS_out);
    return 0;
  }
  if (FLAGS_battery) {
    if (FLAGS_out_dir.empty()) throw InputError("missing --out_dir=DIR for --battery");
    if (FLAGS_format != "h5" && FLAGS_format != "csv") {
      throw InputError("--format: unknown value '" + FLAGS_format + "' (expected h5 or csv)");
    }
    std::error_code error;
    std::filesystem::create_directories(FLAGS_out_dir, error);
    if (error || !std::filesystem::is_directory(FLAGS_out_dir)) {
      throw InputError(FLAGS_out_dir + ": cannot create the folder (" + error.message() + ")");
    }
    for (BatteryEntry& entry :
         PaperBattery(FLAGS_sample_time, FLAGS_lead_in, FLAGS_tail, "." + FLAGS_format)) {
      entry.options.cutoff_frequency = FLAGS_cutoff_frequency;
      const Recording r = MakeSyntheticSignal(entry.options);
      const std::string path = (std::filesystem::path(FLAGS_out_dir) / entry.file_name).string();
      WriteRecording(r, path);
      Report(r, path);
    }
    return 0;
  }
  if (!FLAGS_import_csv.empty() || FLAGS_bundled) {
    if (!FLAGS_import_csv.empty() && FLAGS_bundled) throw InputError("give --import_csv or --bundled, not both");
    ImuImportOptions options;
    options.frame = ParseDeviceFrame(FLAGS_frame);
    options.kind = ParseAccelerationKind(FLAGS_kind);
    options.time_column = FLAGS_time_column;
    options.acc_x_column = FLAGS_acc_x_column;
    options.acc_y_column = FLAGS_acc_y_column;
    options.acc_z_column = FLAGS_acc_z_column;
    options.gyro_x_column = FLAGS_gyro_x_column;
    options.gyro_y_column = FLAGS_gyro_y_column;
    options.gyro_z_column = FLAGS_gyro_z_column;
    options.sample_time = FLAGS_sample_time;
    options.cutoff_frequency = FLAGS_cutoff_frequency;
    CheckOutputName(FLAGS_out, "--out");
    const std::string input = FLAGS_bundled ? BundledRecordingPath() : FLAGS_import_csv;
    const Recording r = ImportImuCsv(input, options);
    CheckStage(r, input);
    WriteRecording(r, FLAGS_out);
    Report(r, FLAGS_out);
    return 0;
  }
  CheckOutputName(FLAGS_out, "--out");
  const Recording r = ReadRecording(FLAGS_convert);
  CheckStage(r, FLAGS_convert);
  WriteRecording(r, FLAGS_out);
  Report(r, FLAGS_out);
  return 0;
}

}  // namespace
}  // namespace cms

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "writes reference signals for the motion-cueing controllers.\n"
      "  cms_signal --shape=doublet --channel=f_y --amplitude=4 --duration=1 --out=f_y_doublet.h5\n"
      "  cms_signal --battery --out_dir=battery\n"
      "  cms_signal --excitation --out=excitation.h5\n"
      "  cms_signal --import_csv=log.csv --frame=frd --kind=accelerometer --out=drive.h5\n"
      "  cms_signal --bundled --out=city.h5\n"
      "  cms_signal --convert=drive.h5 --out=drive.csv\n"
      "See docs/formats.md.");
  if (!cms::cli::ParseFlags("cms_signal", &argc, &argv)) return cms::cli::kExitBadInput;
  try {
    return cms::Run();
  } catch (const cms::InputError& e) {
    std::cerr << "cms_signal: error: " << e.what() << "\n";
    return cms::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "cms_signal: internal error: " << e.what() << "\n";
    return cms::cli::kExitFailed;
  }
}
