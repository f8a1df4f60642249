// cms_robot_sim: the robot side of the RSI link (docs/live.md) for running the live runtime without a
// robot. It is the client and the clock, as a KUKA controller in RSI IPO mode: every t_s, at absolute
// times of CLOCK_MONOTONIC, it sends a <Rob> datagram with the simulated plant's measured positions to
// the controller and waits for the <Sen> answer until the next send time. An answer in time moves the
// robot to first position + correction: the increment new commanded - previous commanded goes to the
// simulated plant (online/plant.h, ideal or vibration, with its noise). A missing answer is late: the
// robot holds its position (a zero increment, i.e. a velocity jump to zero, as the real robot does),
// counts it in Delay and stops after --max_late late answers in a row. Every received correction is
// checked against Table II (position, velocity over one t_s, acceleration): the robot's own limit check.
//   cms_robot_sim [--controller_host=127.0.0.1 --controller_port=49152] [--plant=ideal|vibration]
//                 [--config=FILE] [--initial_q=q0,...,q7] [--duration=60] [--log=ROBOT.h5] [faults]
// Exit codes (io/cli.h): 0 normal end (duration reached, or SIGINT/SIGTERM), 1 stopped because of late
// answers or a limit violation was seen, 2 bad input.
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/parameters.h"
#include "io/atomic_write.h"
#include "io/cli.h"
#include "io/errors.h"
#include "io/h5_util.h"
#include "io/trajectory.h"
#include "online/live/periodic_clock.h"
#include "online/live/rsi_protocol.h"
#include "online/live/udp_socket.h"
#include "online/plant.h"

DEFINE_string(controller_host, "127.0.0.1", "address of the controller (the RSI server)");
DEFINE_int32(controller_port, 49152, "port of the controller");
DEFINE_string(local_host, "127.0.0.1", "local address to send from");
DEFINE_int32(local_port, 0, "local port to send from (0: any free port)");
DEFINE_string(plant, "ideal", "simulated plant: ideal or vibration");
DEFINE_string(config, "", "parameter file (core keys, plant.*, rsi.sign, rsi.offset)");
DEFINE_string(initial_q, "", "8 comma-separated axis positions in model units (m, rad); default x_neutral");
DEFINE_double(duration, 60.0, "seconds of robot time to run");
DEFINE_int32(max_late, 10,
             "stop after this many late answers in a row, like the RSI Ethernet object's maximum of "
             "consecutive late packets (0: never)");
DEFINE_int32(max_late_total, 0,
             "also stop once this many answers in all were late, like an RSI Timeout that counts every late "
             "packet (0: never)");
DEFINE_string(log, "", "the robot's own log, a Trajectory file (.h5) with a /robot group");
DEFINE_double(lose_fraction, 0.0, "fraction of the robot's datagrams not sent (seeded by --seed)");
DEFINE_string(late_answer_at, "",
              "T:COUNT[,T:COUNT...]: ignore the answers of COUNT cycles from robot time T, as if late");
DEFINE_string(garbage_at, "", "T:COUNT[,...]: send COUNT garbage datagrams instead of the robot's from T");
DEFINE_string(nan_position_at, "", "T:COUNT[,...]: send \"nan\" as the A1 position in COUNT datagrams from T");
DEFINE_string(position_jump_at, "",
              "T:DELTA: from robot time T on, the measured position of every axis is off by DELTA "
              "(robot units: degrees for A1-A6, mm for E1, E2)");
DEFINE_uint32(seed, 1, "seed of the fault generators (lost and garbage datagrams)");

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "cms_robot_sim: %s\n", message.c_str());
  return cms::cli::kExitBadInput;
}

std::vector<double> ParseNumbers(const std::string& text, char separator, const std::string& flag) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, separator)) {
    char* end = nullptr;
    const double value = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(value)) {
      throw cms::InputError("--" + flag + ": '" + item + "' is not a finite number");
    }
    values.push_back(value);
  }
  return values;
}

// A fault window: `count` cycles from the first cycle at or after robot time `start`; for
// --position_jump_at, `count` is the jump instead.
struct FaultWindow {
  long first_cycle = 0;
  double count = 0.0;
};

std::vector<FaultWindow> ParseWindows(const std::string& text, const std::string& flag, double sample_time,
                                      bool integer_count) {
  std::vector<FaultWindow> windows;
  if (text.empty()) return windows;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    const std::vector<double> pair = ParseNumbers(item, ':', flag);
    if (pair.size() != 2 || pair[0] < 0.0 || (integer_count && (pair[1] < 0.0 || pair[1] != std::floor(pair[1])))) {
      throw cms::InputError("--" + flag + ": '" + item + "' is not T:" + (integer_count ? "COUNT" : "DELTA") +
                            " with T >= 0" + (integer_count ? " and an integer COUNT >= 0" : ""));
    }
    windows.push_back({static_cast<long>(std::ceil(pair[0] / sample_time - 1e-9)), pair[1]});
  }
  return windows;
}

bool InWindow(const std::vector<FaultWindow>& windows, long cycle) {
  for (const FaultWindow& w : windows) {
    if (cycle >= w.first_cycle && cycle < w.first_cycle + static_cast<long>(w.count)) return true;
  }
  return false;
}

// Table II check of one commanded step (the robot's own limit check). Tolerances: the corrections are
// printed with six decimals, so a commanded position is known to half a unit of 1e-6 robot units.
struct LimitChecker {
  cms::AxisLimits limits;
  double sample_time;
  int reported = 0;
  static constexpr int kMaxReports = 5;

  bool Check(long cycle, const cms::VecAxes& q, const cms::VecAxes& increment,
             const cms::VecAxes& previous_increment) {
    bool ok = true;
    for (int i = 0; i < cms::kNumAxes; ++i) {
      const double quantum = 1e-6 / cms::live::RsiAxisMapping::Scale(i);
      const double v = increment[i] / sample_time;
      const double a = (increment[i] - previous_increment[i]) / (sample_time * sample_time);
      const char* what = nullptr;
      double value = 0.0, limit = 0.0;
      if (q[i] < limits.q_min[i] - quantum || q[i] > limits.q_max[i] + quantum) {
        what = "position", value = q[i], limit = q[i] < limits.q_min[i] ? limits.q_min[i] : limits.q_max[i];
      } else if (std::fabs(v) > limits.v_max[i] * (1 + 1e-9) + 2 * quantum / sample_time) {
        what = "velocity", value = v, limit = limits.v_max[i];
      } else if (std::fabs(a) > limits.u_max[i] * (1 + 1e-9) + 4 * quantum / (sample_time * sample_time)) {
        what = "acceleration", value = a, limit = limits.u_max[i];
      }
      if (what != nullptr) {
        ok = false;
        if (reported++ < kMaxReports) {
          std::fprintf(stderr, "cms_robot_sim: cycle %ld: axis %d %s %.6g beyond the limit %.6g\n", cycle, i,
                       what, value, limit);
        }
      }
    }
    return ok;
  }
};

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "cms_robot_sim [--controller_host=H --controller_port=P] [--plant=ideal|vibration] [--config=FILE] "
      "[--initial_q=q0,...,q7] [--duration=S] [--max_late=N] [--log=ROBOT.h5] [--lose_fraction=F] "
      "[--late_answer_at=T:COUNT] [--garbage_at=T:COUNT] [--nan_position_at=T:COUNT] "
      "[--position_jump_at=T:DELTA] [--seed=N]");
  if (!cms::cli::ParseFlags("cms_robot_sim", &argc, &argv)) return cms::cli::kExitBadInput;

  cms::CmsParameters params = cms::DefaultParameters();
  cms::PlantOptions plant_options;
  cms::live::RsiAxisMapping mapping;
  cms::live::UdpAddress controller, local;
  cms::VecAxes q_initial;
  std::vector<FaultWindow> late_windows, garbage_windows, nan_windows, jump;
  try {
    if (!FLAGS_config.empty()) {
      cms::ConfigFile config = cms::ConfigFile::Load(FLAGS_config);
      cms::ApplyConfig(config, &params);
      cms::ApplyPlantConfig(config, &plant_options);
      cms::live::ApplyRsiConfig(config, &mapping);
      config.CheckAllUsed();
    }
    plant_options.kind = cms::ParsePlantKind(FLAGS_plant);
    q_initial = params.q_neutral;
    if (!FLAGS_initial_q.empty()) {
      const std::vector<double> values = ParseNumbers(FLAGS_initial_q, ',', "initial_q");
      if (values.size() != static_cast<std::size_t>(cms::kNumAxes)) {
        return Fail("--initial_q needs 8 values, got " + std::to_string(values.size()));
      }
      for (int i = 0; i < cms::kNumAxes; ++i) q_initial[i] = values[i];
    }
    for (int i = 0; i < cms::kNumAxes; ++i) {
      if (q_initial[i] < params.limits.q_min[i] || q_initial[i] > params.limits.q_max[i]) {
        return Fail("--initial_q: axis " + std::to_string(i) + " = " + std::to_string(q_initial[i]) +
                    " is outside the limits [" + std::to_string(params.limits.q_min[i]) + ", " +
                    std::to_string(params.limits.q_max[i]) + "]");
      }
    }
    if (!(FLAGS_duration > 0.0) || !std::isfinite(FLAGS_duration)) return Fail("--duration must be positive");
    if (FLAGS_max_late < 0 || FLAGS_max_late_total < 0) return Fail("--max_late and --max_late_total must be >= 0");
    if (!(FLAGS_lose_fraction >= 0.0 && FLAGS_lose_fraction <= 1.0)) return Fail("--lose_fraction must be in [0, 1]");
    late_windows = ParseWindows(FLAGS_late_answer_at, "late_answer_at", params.sample_time, true);
    garbage_windows = ParseWindows(FLAGS_garbage_at, "garbage_at", params.sample_time, true);
    nan_windows = ParseWindows(FLAGS_nan_position_at, "nan_position_at", params.sample_time, true);
    jump = ParseWindows(FLAGS_position_jump_at, "position_jump_at", params.sample_time, false);
    if (jump.size() > 1) return Fail("--position_jump_at takes one T:DELTA");
    controller = cms::live::UdpAddress::Parse(FLAGS_controller_host, FLAGS_controller_port);
    local = cms::live::UdpAddress::Parse(FLAGS_local_host, FLAGS_local_port);
  } catch (const cms::ConfigError& e) {
    return Fail(e.what());
  } catch (const cms::InputError& e) {
    return Fail(e.what());
  } catch (const std::invalid_argument& e) {
    return Fail(e.what());
  }

  cms::live::UdpSocket socket;
  try {
    socket.Open(local);
  } catch (const std::exception& e) {
    return Fail(e.what());
  }

  cms::live::InstallStopSignals();

  const double ts = params.sample_time;
  const long long ts_ns = std::llround(ts * 1e9);
  const long cycles = static_cast<long>(std::ceil(FLAGS_duration / ts - 1e-9));
  const std::uint64_t ipoc_step = static_cast<std::uint64_t>(std::llround(ts * 1000.0));  // ms, as KUKA

  cms::VecX x0 = cms::VecX::Zero();
  x0.head<cms::kNumAxes>() = q_initial;
  cms::PlantSimulator plant(params, plant_options, x0);
  LimitChecker checker{params.limits, ts};
  std::mt19937 fault_rng(FLAGS_seed);
  std::bernoulli_distribution lose(FLAGS_lose_fraction);
  cms::live::RsiParser parser;

  // Per cycle log rows.
  std::vector<cms::VecX> x_rows;
  std::vector<cms::VecU> u_rows;
  std::vector<cms::VecY> y_measured_rows, y_model_rows;
  std::vector<cms::VecAxes> commanded_rows;
  std::vector<double> ipoc_rows, delay_rows, late_rows, violation_rows;
  const std::size_t reserve = static_cast<std::size_t>(std::min<long>(cycles, 1L << 20));
  for (auto* v : {&ipoc_rows, &delay_rows, &late_rows, &violation_rows}) v->reserve(reserve);
  x_rows.reserve(reserve);

  cms::VecAxes q_commanded = q_initial, previous_increment = cms::VecAxes::Zero();
  std::uint64_t delay_count = 0, lost = 0, garbage = 0, nan_sent = 0, foreign = 0, bad_answers = 0,
                stale_answers = 0, duplicate_answers = 0, limit_violations = 0, send_failures = 0,
                own_overruns = 0;
  int consecutive_late = 0;
  bool stopped_late = false;
  char out[cms::live::kMaxDatagramSize + 1];
  char in[cms::live::kMaxDatagramSize + 1];

  timespec send_time = cms::live::MonotonicNow();
  for (long cycle = 0; cycle < cycles; ++cycle) {
    if (!cms::live::SleepUntil(send_time)) break;
    // A real robot's interpolation cycle never stalls; this emulator, on a shared machine, can. When it
    // wakes more than half a cycle behind its own schedule, the missed cycles are not sent (robot time
    // pauses) and the schedule restarts from now: otherwise each missed cycle would be sent at once with
    // no time left for its answer and counted as the controller's late answer.
    if (cms::live::SecondsUntil(send_time) < -0.5 * ts) {
      ++own_overruns;
      send_time = cms::live::MonotonicNow();
    }
    const double t = cycle * ts;
    const std::uint64_t ipoc = 1000 + static_cast<std::uint64_t>(cycle) * ipoc_step;

    // The datagram of this cycle: measured positions of the present state, setpoint = commanded.
    cms::live::RobotDatagram robot;
    cms::VecAxes measured = plant.Measure().q;
    mapping.ToRobot(measured, &robot.robot_values);
    if (!jump.empty() && cycle >= jump[0].first_cycle) robot.robot_values.array() += jump[0].count;
    mapping.ToRobot(q_commanded, &robot.setpoint_values);
    robot.has_setpoint = true;
    robot.ipoc = ipoc;
    robot.delay = delay_count;
    robot.has_delay = true;
    int size = cms::live::FormatRobot(robot, out, sizeof(out));
    if (size < 0) return Fail("cannot format the robot datagram (positions not finite?)");
    if (InWindow(nan_windows, cycle)) {
      // Replace the first number of AIPos A1 by nan.
      std::string text(out, size);
      const std::size_t at = text.find("<AIPos A1=\"");
      const std::size_t value = at + 11, end = text.find('"', value);
      text.replace(value, end - value, "nan");
      size = static_cast<int>(text.size());
      text.copy(out, text.size());
      ++nan_sent;
    }
    if (InWindow(garbage_windows, cycle)) {
      ++garbage;
      const int kind = fault_rng() % 3;
      if (kind == 0) {  // random bytes
        size = 1 + fault_rng() % 200;
        for (int i = 0; i < size; ++i) out[i] = static_cast<char>(fault_rng());
      } else if (kind == 1) {  // truncated
        size = fault_rng() % size;
      } else {  // bytes changed
        for (int i = 0; i < 8; ++i) out[fault_rng() % size] = static_cast<char>(fault_rng());
      }
    }
    if (lose(fault_rng)) {
      ++lost;
    } else if (!socket.Send(out, static_cast<std::size_t>(size), controller)) {
      ++send_failures;
    }

    // Wait for the answer until the next send time.
    send_time = cms::live::AddNanoseconds(send_time, ts_ns);
    bool answered = false;
    cms::live::CorrectionDatagram answer;
    for (int reads = 0; reads < 1000; ++reads) {
      const double remaining = cms::live::SecondsUntil(send_time);
      std::size_t received = 0;
      cms::live::UdpAddress from;
      const cms::live::UdpReceiveStatus status =
          socket.Receive(in, sizeof(in) - 1, &received, &from, remaining > 0.0 ? remaining : 0.0);
      if (status == cms::live::UdpReceiveStatus::kTimeout) {
        if (remaining <= 0.0 || cms::live::StopRequested()) break;
        continue;
      }
      if (status == cms::live::UdpReceiveStatus::kError) break;
      if (!from.SameHostAndPort(controller)) {
        ++foreign;
        continue;
      }
      cms::live::CorrectionDatagram parsed;
      if (status == cms::live::UdpReceiveStatus::kTruncated ||
          parser.ParseCorrection(in, received, &parsed) != cms::live::RsiParseStatus::kOk) {
        ++bad_answers;
        continue;
      }
      if (parsed.ipoc != ipoc) {
        ++stale_answers;  // the answer to an earlier cycle, after its deadline
        continue;
      }
      if (answered) {
        ++duplicate_answers;
        continue;
      }
      answered = true;
      answer = parsed;
    }

    const bool late = !answered || InWindow(late_windows, cycle);
    cms::VecAxes increment = cms::VecAxes::Zero();
    bool violation = false;
    if (!late) {
      cms::VecAxes correction;
      mapping.DeltaFromRobot(answer.correction, &correction);
      const cms::VecAxes q_new = q_initial + correction;
      increment = q_new - q_commanded;
      violation = !checker.Check(cycle, q_new, increment, previous_increment);
      if (violation) ++limit_violations;
      q_commanded = q_new;
      consecutive_late = 0;
    } else {
      ++delay_count;  // hold: zero increment
      ++consecutive_late;
    }

    x_rows.push_back(plant.state());
    const cms::VecU u = plant.Step(increment);
    u_rows.push_back(u);
    y_measured_rows.push_back(plant.imu());
    y_model_rows.push_back(plant.imu_noise_free());
    commanded_rows.push_back(q_commanded);
    ipoc_rows.push_back(static_cast<double>(ipoc));
    delay_rows.push_back(static_cast<double>(delay_count));
    late_rows.push_back(late ? 1.0 : 0.0);
    violation_rows.push_back(violation ? 1.0 : 0.0);
    previous_increment = increment;
    if ((FLAGS_max_late > 0 && consecutive_late >= FLAGS_max_late) ||
        (FLAGS_max_late_total > 0 && delay_count >= static_cast<std::uint64_t>(FLAGS_max_late_total))) {
      stopped_late = true;
      std::fprintf(stderr, "cms_robot_sim: %d late answers in a row, %llu in all, at cycle %ld (t = %.3f s): stopped\n",
                   consecutive_late, static_cast<unsigned long long>(delay_count), cycle, t);
      break;
    }
  }
  const bool interrupted = cms::live::StopRequested();
  const long rows = static_cast<long>(x_rows.size());

  const char* status = stopped_late ? "stopped_late" : interrupted ? "interrupted" : "completed";
  std::printf("cms_robot_sim: %ld cycles (%.3f s), %s; late %llu, lost %llu, garbage %llu, nan %llu, "
              "foreign %llu, bad answers %llu, stale answers %llu, limit violations %llu, own overruns %llu\n",
              rows, rows * ts, status, static_cast<unsigned long long>(delay_count),
              static_cast<unsigned long long>(lost), static_cast<unsigned long long>(garbage),
              static_cast<unsigned long long>(nan_sent), static_cast<unsigned long long>(foreign),
              static_cast<unsigned long long>(bad_answers), static_cast<unsigned long long>(stale_answers),
              static_cast<unsigned long long>(limit_violations), static_cast<unsigned long long>(own_overruns));

  if (!FLAGS_log.empty() && rows > 0) {
    cms::Trajectory log;
    log.model = "SM";
    log.stage_time = params.stage_time();
    log.status = status;
    log.objective = std::nan("");
    log.time.resize(rows);
    log.q.resize(rows, cms::kNumAxes);
    log.v.resize(rows, cms::kNumAxes);
    log.u.resize(rows, cms::kNumAxes);
    log.y_reference = Eigen::MatrixXd::Zero(rows, cms::kNy);
    log.y_model.resize(rows, cms::kNy);
    log.y_measured.resize(rows, cms::kNy);
    Eigen::MatrixXd commanded(rows, cms::kNumAxes);
    for (long i = 0; i < rows; ++i) {
      log.time(i) = i * ts;
      log.q.row(i) = x_rows[i].head<cms::kNumAxes>().transpose();
      log.v.row(i) = x_rows[i].tail<cms::kNumAxes>().transpose();
      log.u.row(i) = u_rows[i].transpose();
      log.y_model.row(i) = y_model_rows[i].transpose();
      log.y_measured.row(i) = y_measured_rows[i].transpose();
      commanded.row(i) = commanded_rows[i].transpose();
    }
    log.string_attributes["source"] = "cms_robot_sim";
    log.string_attributes["plant"] = cms::ToString(plant_options.kind);
    log.numeric_attributes["sample_time"] = ts;
    auto vector = [](const std::vector<double>& v) {
      return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())).eval();
    };
    try {
      cms::WriteFileAtomically(FLAGS_log, [&](const std::string& tmp_path) {
        cms::WriteTrajectory(log, tmp_path);
        H5::H5File file(tmp_path, H5F_ACC_RDWR);
        cms::h5::WriteVector(file, "robot/ipoc", vector(ipoc_rows));
        cms::h5::WriteVector(file, "robot/delay", vector(delay_rows));
        cms::h5::WriteVector(file, "robot/late", vector(late_rows));
        cms::h5::WriteVector(file, "robot/limit_violation", vector(violation_rows));
        cms::h5::WriteMatrix(file, "robot/q_commanded", commanded);
        H5::Group group = file.openGroup("robot");
        const std::pair<const char*, std::uint64_t> counts[] = {
            {"late", delay_count},         {"lost", lost},
            {"garbage", garbage},          {"nan_positions", nan_sent},
            {"foreign", foreign},          {"bad_answers", bad_answers},
            {"stale_answers", stale_answers}, {"duplicate_answers", duplicate_answers},
            {"limit_violations", limit_violations}, {"send_failures", send_failures},
            {"own_overruns", own_overruns}};
        for (const auto& [name, value] : counts) cms::h5::WriteAttribute(group, name, static_cast<double>(value));
        cms::h5::WriteAttribute(group, "max_late", static_cast<double>(FLAGS_max_late));
        cms::h5::WriteAttribute(group, "max_late_total", static_cast<double>(FLAGS_max_late_total));
        cms::h5::WriteAttribute(group, "stopped_late", stopped_late ? 1.0 : 0.0);
      });
    } catch (const cms::InputError& e) {
      return Fail(e.what());
    } catch (const H5::Exception& e) {
      return Fail("cannot write " + FLAGS_log + ": " + e.getDetailMsg());
    }
  }
  return (stopped_late || limit_violations > 0) ? cms::cli::kExitFailed : cms::cli::kExitOk;
}
