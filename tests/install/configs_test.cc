// The example configs (configs/, docs/install.md "Example configs"): each file loads through the
// config readers of the programs it is for, exactly as those programs read --config, and gives
// exactly their defaults. Two further checks keep the files complete and the comparison honest:
//   - every key the readers take is in the file: the string literals of the readers' sources are
//     probed (a key the readers take is consumed, or rejected by name; anything else is left unused),
//     so a key added to a reader fails here until the file lists it;
//   - the comparison covers every key: each key of the file, changed to another valid value, must
//     change the compared state (a key whose field the comparison misses fails here).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/parameters.h"
#include "online/closed_loop.h"
#include "online/control_cycle.h"
#include "online/live/live_runtime.h"
#include "online/live/rsi_protocol.h"
#include "online/plant.h"
#include "online/presets.h"

namespace cms {
namespace {

const std::string kSourceDir = CMS_SOURCE_DIR;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// Everything a config file can set, in one place; each program reads part of it.
struct ConfigState {
  CmsParameters params = DefaultParameters();
  ControlCycleOptions cycle;
  PlantOptions plant;
  live::RsiAxisMapping mapping;
};

// Appends "name: a != b" to *diff when they differ.
template <typename T>
void Compare(const std::string& name, const T& a, const T& b, std::string* diff) {
  if (!(a == b)) *diff += name + " differs; ";
}
template <typename Derived>
void CompareMatrix(const std::string& name, const Eigen::MatrixBase<Derived>& a,
                   const Eigen::MatrixBase<Derived>& b, std::string* diff) {
  if (a != b) *diff += name + " differs; ";
}

// Field by field, exactly: the files write the defaults as the code has them (shortest round-trip
// decimals), so every value must parse to the same double.
std::string Differences(const ConfigState& a, const ConfigState& b) {
  std::string d;
  const CmsParameters& p = a.params;
  const CmsParameters& q = b.params;
  Compare("sample_time", p.sample_time, q.sample_time, &d);
  Compare("stage_steps", p.stage_steps, q.stage_steps, &d);
  Compare("horizon", p.horizon, q.horizon, &d);
  Compare("fine_stages", p.fine_stages, q.fine_stages, &d);
  Compare("coarse_stages", p.coarse_stages, q.coarse_stages, &d);
  Compare("coarse_stage_steps", p.coarse_stage_steps, q.coarse_stage_steps, &d);
  for (int i = 0; i < kNumDhAxes; ++i) {
    const std::string row = "dh[" + std::to_string(i) + "].";
    Compare(row + "a", p.dh[i].a, q.dh[i].a, &d);
    Compare(row + "d", p.dh[i].d, q.dh[i].d, &d);
    Compare(row + "alpha", p.dh[i].alpha, q.dh[i].alpha, &d);
    Compare(row + "theta_offset", p.dh[i].theta_offset, q.dh[i].theta_offset, &d);
    Compare(row + "theta_sign", p.dh[i].theta_sign, q.dh[i].theta_sign, &d);
    Compare(row + "prismatic", p.dh[i].prismatic, q.dh[i].prismatic, &d);
  }
  CompareMatrix("head_offset", p.head_offset, q.head_offset, &d);
  CompareMatrix("head_rotation", p.head_rotation, q.head_rotation, &d);
  Compare("cabin_radius", p.cabin_radius, q.cabin_radius, &d);
  Compare("cabin_zero", p.cabin_zero, q.cabin_zero, &d);
  CompareMatrix("gravity", p.gravity, q.gravity, &d);
  CompareMatrix("q_min", p.limits.q_min, q.limits.q_min, &d);
  CompareMatrix("q_max", p.limits.q_max, q.limits.q_max, &d);
  CompareMatrix("v_max", p.limits.v_max, q.limits.v_max, &d);
  CompareMatrix("v_max_terminal", p.limits.v_max_terminal, q.limits.v_max_terminal, &d);
  CompareMatrix("u_max", p.limits.u_max, q.limits.u_max, &d);
  CompareMatrix("w_u", p.w_u, q.w_u, &d);
  CompareMatrix("w_q", p.w_q, q.w_q, &d);
  CompareMatrix("w_v", p.w_v, q.w_v, &d);
  CompareMatrix("w_q_terminal", p.w_q_terminal, q.w_q_terminal, &d);
  CompareMatrix("w_v_terminal", p.w_v_terminal, q.w_v_terminal, &d);
  CompareMatrix("w_y", p.w_y, q.w_y, &d);
  CompareMatrix("q_neutral", p.q_neutral, q.q_neutral, &d);
  for (int c = 0; c < 3; ++c) {
    const VibrationChannel& v = p.vibration[c];
    const VibrationChannel& w = q.vibration[c];
    const std::string name = "vibration[" + std::to_string(c) + "]";
    Compare(name, std::vector<double>{v.delay, v.b2, v.b1, v.b0, v.a1, v.a0},
            std::vector<double>{w.delay, w.b2, w.b1, w.b0, w.a1, w.a0}, &d);
  }
  Compare("angular_velocity_delay", p.angular_velocity_delay, q.angular_velocity_delay, &d);
  Compare("tightening_steps", p.tightening_steps, q.tightening_steps, &d);
  Compare("tightening_alpha", p.tightening_alpha, q.tightening_alpha, &d);
  Compare("levenberg_marquardt", p.levenberg_marquardt, q.levenberg_marquardt, &d);

  const ControlCycleOptions& c = a.cycle;
  const ControlCycleOptions& e = b.cycle;
  Compare("rti.accept_max_iterations_residual", c.rti.accept_max_iterations_residual,
          e.rti.accept_max_iterations_residual, &d);
  Compare("rti.track_state_reference", c.rti.track_state_reference, e.rti.track_state_reference, &d);
  CompareMatrix("rti.state_tracking_w_q", c.rti.state_tracking_w_q, e.rti.state_tracking_w_q, &d);
  CompareMatrix("rti.state_tracking_w_v", c.rti.state_tracking_w_v, e.rti.state_tracking_w_v, &d);
  Compare("rti.brake_deceleration_fraction", c.rti.brake_deceleration_fraction,
          e.rti.brake_deceleration_fraction, &d);
  CompareMatrix("rti.command_resolution", c.rti.command_resolution, e.rti.command_resolution, &d);
  Compare("rti.feedback_phase", c.rti.feedback_phase, e.rti.feedback_phase, &d);
  Compare("rti.max_sqp_iterations", c.rti.max_sqp_iterations, e.rti.max_sqp_iterations, &d);
  Compare("rti.preparation_budget", c.rti.preparation_budget_s, e.rti.preparation_budget_s, &d);
  Compare("rti.first_plan_max_iterations", c.rti.first_plan_max_iterations, e.rti.first_plan_max_iterations, &d);
  Compare("rti.first_plan_input_step", c.rti.first_plan_input_step, e.rti.first_plan_input_step, &d);
  Compare("rti.first_plan_objective_stall", c.rti.first_plan_objective_stall, e.rti.first_plan_objective_stall,
          &d);
  Compare("rti.injected_iteration_delay", c.rti.injected_iteration_delay_s, e.rti.injected_iteration_delay_s, &d);
  Compare("rti.qp.warm_start", c.rti.qp.warm_start, e.rti.qp.warm_start, &d);
  CompareMatrix("kalman.process_noise_q", c.kalman.process_noise_q, e.kalman.process_noise_q, &d);
  CompareMatrix("kalman.process_noise_v", c.kalman.process_noise_v, e.kalman.process_noise_v, &d);
  CompareMatrix("kalman.measurement_noise_q", c.kalman.measurement_noise_q, e.kalman.measurement_noise_q, &d);
  CompareMatrix("kalman.measurement_noise_v", c.kalman.measurement_noise_v, e.kalman.measurement_noise_v, &d);
  Compare("kalman.initial_std_q", c.kalman.initial_std_q, e.kalman.initial_std_q, &d);
  Compare("kalman.initial_std_v", c.kalman.initial_std_v, e.kalman.initial_std_v, &d);
  Compare("guard.max_position_jump", c.guard.max_position_jump, e.guard.max_position_jump, &d);
  Compare("guard.max_velocity_jump", c.guard.max_velocity_jump, e.guard.max_velocity_jump, &d);
  const SupervisorOptions& s = c.supervisor;
  const SupervisorOptions& t = e.supervisor;
  Compare("supervisor.max_consecutive_qp_failures", s.max_consecutive_qp_failures,
          t.max_consecutive_qp_failures, &d);
  Compare("supervisor.max_consecutive_rejected_measurements", s.max_consecutive_rejected_measurements,
          t.max_consecutive_rejected_measurements, &d);
  Compare("supervisor.max_consecutive_overruns", s.max_consecutive_overruns, t.max_consecutive_overruns, &d);
  Compare("supervisor.max_consecutive_bad_datagrams", s.max_consecutive_bad_datagrams,
          t.max_consecutive_bad_datagrams, &d);
  Compare("supervisor.late_answer_latency", s.late_answer_latency_s, t.late_answer_latency_s, &d);
  Compare("supervisor.reference_timeout", s.reference_timeout_s, t.reference_timeout_s, &d);
  Compare("cycle.initial_state", c.initial_state, e.initial_state, &d);
  Compare("cycle.neutral_position_tolerance", c.neutral_position_tolerance, e.neutral_position_tolerance, &d);
  Compare("cycle.rest_velocity_tolerance", c.rest_velocity_tolerance, e.rest_velocity_tolerance, &d);
  Compare("qp_dump.directory", c.qp_dump_directory, e.qp_dump_directory, &d);
  Compare("qp_dump.min_interval", c.qp_dump_min_interval_s, e.qp_dump_min_interval_s, &d);
  Compare("qp_dump.max_files", c.qp_dump_max_files, e.qp_dump_max_files, &d);
  Compare("alternative_plan.enabled", c.alternative.enabled, e.alternative.enabled, &d);
  Compare("alternative_plan.parallel", c.alternative.parallel, e.alternative.parallel, &d);
  Compare("alternative_plan.preparation_wait", c.alternative.preparation_wait, e.alternative.preparation_wait, &d);
  Compare("alternative_plan.margin", c.alternative.margin, e.alternative.margin, &d);
  Compare("alternative_plan.check_interval", c.alternative.check_interval, e.alternative.check_interval, &d);
  Compare("alternative_plan.confirmations", c.alternative.confirmations, e.alternative.confirmations, &d);
  Compare("alternative_plan.immediate_margin", c.alternative.immediate_margin, e.alternative.immediate_margin, &d);
  Compare("alternative_plan.distinct_wrist", c.alternative.distinct_wrist, e.alternative.distinct_wrist, &d);
  Compare("alternative_plan.useless_ratio", c.alternative.useless_ratio, e.alternative.useless_ratio, &d);
  Compare("alternative_plan.wait_for_distinct_mirror", c.alternative.wait_for_distinct_mirror,
          e.alternative.wait_for_distinct_mirror, &d);
  Compare("alternative_plan.levenberg_marquardt", c.alternative.levenberg_marquardt,
          e.alternative.levenberg_marquardt, &d);
  Compare("alternative_plan.max_sqp_iterations", c.alternative.max_sqp_iterations,
          e.alternative.max_sqp_iterations, &d);
  Compare("alternative_plan.preparation_budget", c.alternative.preparation_budget,
          e.alternative.preparation_budget, &d);

  Compare("plant.kind", a.plant.kind, b.plant.kind, &d);
  Compare("plant.imu_force_noise", a.plant.imu_force_noise, b.plant.imu_force_noise, &d);
  Compare("plant.imu_rate_noise", a.plant.imu_rate_noise, b.plant.imu_rate_noise, &d);
  Compare("plant.position_noise", a.plant.position_noise, b.plant.position_noise, &d);
  Compare("plant.velocity_noise", a.plant.velocity_noise, b.plant.velocity_noise, &d);
  Compare("plant.seed", a.plant.seed, b.plant.seed, &d);
  Compare("rsi.sign", a.mapping.sign, b.mapping.sign, &d);
  Compare("rsi.offset", a.mapping.offset, b.mapping.offset, &d);
  return d;
}

// One file of configs/ and the programs that read it, with those programs' own starting values and
// their sequence of readers (as in their main()).
struct Scope {
  std::string file;
  std::vector<std::string> reader_sources;  // where the keys of this file are read
  std::function<ConfigState()> program_defaults;
  std::function<void(ConfigFile&, ConfigState*)> read;
};

std::vector<Scope> Scopes() {
  std::vector<Scope> scopes;
  // Every program's --config (cms_model, cms_offline, cms_identify, ... through LoadParameters).
  scopes.push_back({"default.cfg",
                    {"core/config.cc"},
                    [] { return ConfigState(); },
                    [](ConfigFile& config, ConfigState* s) { ApplyConfig(config, &s->params); }});
  // cms_online (online/cms_online_main.cc): the closed loop's RTI and filter options start the cycle,
  // then --preset=default.
  scopes.push_back({"online.cfg",
                    {"online/control_cycle.cc", "online/kalman_filter.cc", "online/measurement_guard.cc",
                     "online/plant.cc"},
                    [] {
                      ConfigState s;
                      const ClosedLoopOptions options;
                      s.cycle = options.cycle;
                      s.cycle.rti = options.rti;
                      s.cycle.kalman = options.kalman;
                      ApplyPreset("default", &s.params, &s.cycle);
                      s.plant = options.plant;
                      return s;
                    },
                    [](ConfigFile& config, ConfigState* s) {
                      ApplyConfig(config, &s->params);
                      ApplyPlantConfig(config, &s->plant);
                      ApplyControlCycleConfig(config, &s->cycle);
                    }});
  // cms_live (online/live/cms_live_main.cc): the cycle starts with the closed loop's tight prior, then
  // --preset=default.
  scopes.push_back({"live.cfg",
                    {"online/control_cycle.cc", "online/kalman_filter.cc", "online/measurement_guard.cc",
                     "online/live/rsi_protocol.cc"},
                    [] {
                      ConfigState s;
                      const live::LiveOptions options;
                      s.cycle = options.cycle;
                      s.cycle.kalman = ClosedLoopOptions::TightPrior();
                      ApplyPreset("default", &s.params, &s.cycle);
                      s.mapping = options.mapping;
                      return s;
                    },
                    [](ConfigFile& config, ConfigState* s) {
                      ApplyConfig(config, &s->params);
                      ApplyControlCycleConfig(config, &s->cycle);
                      live::ApplyRsiConfig(config, &s->mapping);
                    }});
  // cms_robot_sim (online/live/cms_robot_sim_main.cc).
  scopes.push_back({"robot_sim.cfg",
                    {"online/plant.cc", "online/live/rsi_protocol.cc"},
                    [] { return ConfigState(); },
                    [](ConfigFile& config, ConfigState* s) {
                      ApplyConfig(config, &s->params);
                      ApplyPlantConfig(config, &s->plant);
                      live::ApplyRsiConfig(config, &s->mapping);
                    }});
  return scopes;
}

// Reads `text` the way the program does: the readers, then CheckAllUsed. Returns the state.
ConfigState Read(const Scope& scope, const std::string& text, const std::string& source) {
  ConfigFile config = ConfigFile::Parse(text, source);
  ConfigState state = scope.program_defaults();
  scope.read(config, &state);
  config.CheckAllUsed();
  return state;
}

std::string PathOf(const Scope& scope) { return kSourceDir + "/configs/" + scope.file; }

// The keys and values of a config file, by a reader independent of ConfigFile.
std::map<std::string, std::vector<double>> KeysOf(const std::string& text) {
  std::map<std::string, std::vector<double>> keys;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    std::string key = line.substr(0, eq);
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    std::vector<double> values;
    std::stringstream list(line.substr(eq + 1));
    std::string item;
    while (std::getline(list, item, ',')) values.push_back(std::stod(item));
    keys[key] = values;
  }
  return keys;
}

std::string Line(const std::string& key, const std::vector<double>& values) {
  std::string line = key + " =";
  char buffer[40];
  for (size_t i = 0; i < values.size(); ++i) {
    std::snprintf(buffer, sizeof(buffer), "%s %.17g", i == 0 ? "" : ",", values[i]);
    line += buffer;
  }
  return line + "\n";
}

// True if `key = 0` alone is taken by the scope's readers (used, or rejected by name).
bool ReadersTake(const Scope& scope, const std::string& key) {
  ConfigFile config = ConfigFile::Parse(key + " = 0\n", "<probe>");
  ConfigState state = scope.program_defaults();
  try {
    scope.read(config, &state);
  } catch (const std::exception&) {
    return true;  // the defaults alone are valid: the error is about this key
  }
  try {
    config.CheckAllUsed();
  } catch (const ConfigError&) {
    return false;
  }
  return true;
}

TEST(ConfigsTest, EveryFileIsTested) {
  std::set<std::string> tested, present;
  for (const Scope& scope : Scopes()) tested.insert(scope.file);
  for (const auto& entry : std::filesystem::directory_iterator(kSourceDir + "/configs")) {
    if (entry.path().extension() == ".cfg") present.insert(entry.path().filename().string());
  }
  EXPECT_EQ(present, tested);
}

TEST(ConfigsTest, EachFileGivesItsProgramsDefaults) {
  for (const Scope& scope : Scopes()) {
    SCOPED_TRACE(scope.file);
    const std::string path = PathOf(scope);
    ConfigState state;
    ASSERT_NO_THROW(state = Read(scope, ReadText(path), path));
    EXPECT_EQ(Differences(state, scope.program_defaults()), "");
  }
}

TEST(ConfigsTest, DefaultFileGivesDefaultParametersThroughLoadParameters) {
  ConfigState loaded;
  loaded.params = LoadParameters(kSourceDir + "/configs/default.cfg");
  EXPECT_EQ(Differences(loaded, ConfigState()), "");
}

TEST(ConfigsTest, DefaultFileCombinesWithEachProgramFile) {
  // A program takes one --config: default.cfg followed by a program's file is one valid file.
  const std::string defaults = ReadText(kSourceDir + "/configs/default.cfg");
  for (const Scope& scope : Scopes()) {
    if (scope.file == "default.cfg") continue;
    SCOPED_TRACE(scope.file);
    ConfigState state;
    ASSERT_NO_THROW(state = Read(scope, defaults + ReadText(PathOf(scope)), "<combined>"));
    EXPECT_EQ(Differences(state, scope.program_defaults()), "");
  }
}

TEST(ConfigsTest, EachFileListsEveryKeyItsReadersTake) {
  const std::regex literal("\"([a-z][a-z0-9_]*(\\.[a-z0-9_]+)*)\"");
  const Scope core = Scopes()[0];
  for (const Scope& scope : Scopes()) {
    SCOPED_TRACE(scope.file);
    const auto keys = KeysOf(ReadText(PathOf(scope)));
    std::set<std::string> candidates;
    for (const std::string& source : scope.reader_sources) {
      const std::string text = ReadText(kSourceDir + "/" + source);
      for (std::sregex_iterator it(text.begin(), text.end(), literal), end; it != end; ++it) {
        candidates.insert((*it)[1]);
      }
    }
    int taken = 0;
    for (const std::string& candidate : candidates) {
      // Core keys belong to default.cfg, whichever source names them.
      if (scope.file != core.file && ReadersTake(core, candidate)) continue;
      if (!ReadersTake(scope, candidate)) continue;
      ++taken;
      EXPECT_TRUE(keys.count(candidate)) << "key '" << candidate << "' (read in "
                                         << scope.reader_sources[0] << "...) is missing from configs/"
                                         << scope.file;
    }
    EXPECT_GT(taken, 0) << "no key found in the readers' sources";
  }
}

TEST(ConfigsTest, ComparisonCoversEveryKey) {
  for (const Scope& scope : Scopes()) {
    SCOPED_TRACE(scope.file);
    const ConfigState defaults = scope.program_defaults();
    for (const auto& [key, values] : KeysOf(ReadText(PathOf(scope)))) {
      // Other valid values: shifted (reals and integers), negated (signs), rows rotated (a rotation).
      std::vector<std::vector<double>> changes;
      for (double delta : {1e-3, -1e-3, 1.0, -1.0}) {
        std::vector<double> v = values;
        for (double& x : v) x += delta;
        changes.push_back(v);
      }
      std::vector<double> negated = values;
      for (double& x : negated) x = -x;
      changes.push_back(negated);
      if (values.size() == 9) {
        std::vector<double> rotated(values.begin() + 3, values.end());
        rotated.insert(rotated.end(), values.begin(), values.begin() + 3);
        changes.push_back(rotated);
      }
      bool changed = false;
      for (const std::vector<double>& change : changes) {
        if (change == values) continue;
        ConfigState state;
        try {
          state = Read(scope, Line(key, change), "<changed>");
        } catch (const std::exception&) {
          continue;  // not a valid value of this key
        }
        EXPECT_NE(Differences(state, defaults), "")
            << "changing '" << key << "' changes nothing the comparison looks at";
        changed = true;
        break;
      }
      EXPECT_TRUE(changed) << "no valid other value found for '" << key << "'";
    }
  }
}

}  // namespace
}  // namespace cms
