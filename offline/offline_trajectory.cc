#include "offline/offline_trajectory.h"

#include <cmath>

#include "io/errors.h"

namespace cms {
namespace {

constexpr const char* kRmsNames[6] = {"rms_f_x",     "rms_f_y",     "rms_f_z",
                                      "rms_omega_x", "rms_omega_y", "rms_omega_z"};

}  // namespace

Trajectory ToTrajectory(const OfflineSolution& s) {
  Trajectory t;
  t.model = ToString(s.model);
  t.stage_time = s.stage_time;
  t.status = ToString(s.summary.status);
  t.objective = s.summary.objective;
  t.time = s.time;
  t.q = s.q;
  t.v = s.v;
  t.u = s.u;
  t.y_reference = s.y_reference;
  t.y_model = s.y_model;
  t.numeric_attributes["iterations"] = s.summary.iterations;
  t.numeric_attributes["wall_time"] = s.summary.wall_time;
  t.numeric_attributes["stage_steps"] = s.stage_steps;
  t.numeric_attributes["sample_time"] = s.sample_time;
  t.numeric_attributes["max_dynamics_violation"] = s.summary.max_dynamics_violation;
  for (int c = 0; c < 6; ++c) t.numeric_attributes[kRmsNames[c]] = s.summary.rms_error[c];
  t.string_attributes["ipopt_status"] = s.summary.ipopt_status;
  return t;
}

OfflineSolution FromTrajectory(const Trajectory& t, const std::string& where) {
  OfflineSolution s;
  if (!ParseOfflineModel(t.model, &s.model)) {
    throw InputError(where + ": model attribute '" + t.model + "' is neither SM nor AM");
  }
  s.stage_time = t.stage_time;
  const auto number = [&](const char* name, double fallback) {
    const auto it = t.numeric_attributes.find(name);
    return it == t.numeric_attributes.end() ? fallback : it->second;
  };
  s.stage_steps = static_cast<int>(std::lround(number("stage_steps", 0.0)));
  s.sample_time = number("sample_time", 0.0);
  s.time = t.time;
  s.q = t.q;
  s.v = t.v;
  s.u = t.u;
  s.w.setZero(t.q.rows(), 6);
  s.y_reference = t.y_reference;
  s.y_model = t.y_model;
  s.summary.objective = t.objective;
  s.summary.iterations = static_cast<int>(number("iterations", 0.0));
  s.summary.wall_time = number("wall_time", 0.0);
  s.summary.num_stages = static_cast<int>(t.q.rows()) - 1;
  s.summary.max_dynamics_violation = number("max_dynamics_violation", 0.0);
  for (int c = 0; c < 6; ++c) s.summary.rms_error[c] = number(kRmsNames[c], 0.0);
  const auto it = t.string_attributes.find("ipopt_status");
  if (it != t.string_attributes.end()) s.summary.ipopt_status = it->second;
  // The status attribute is informative only; a warm start does not need it.
  s.summary.status = OfflineStatus::kNotSolved;
  for (OfflineStatus st :
       {OfflineStatus::kSolved, OfflineStatus::kAcceptable, OfflineStatus::kMaxIterations,
        OfflineStatus::kMaxWallTime, OfflineStatus::kInfeasible, OfflineStatus::kFailed}) {
    if (t.status == ToString(st)) s.summary.status = st;
  }
  return s;
}

void WriteOfflineSolution(const OfflineSolution& solution, const std::string& path,
                          const std::map<std::string, std::string>& string_attributes) {
  Trajectory t = ToTrajectory(solution);
  for (const auto& [name, value] : string_attributes) t.string_attributes[name] = value;
  WriteTrajectory(t, path);
}

OfflineSolution ReadOfflineSolution(const std::string& path) {
  return FromTrajectory(ReadTrajectory(path), path);
}

}  // namespace cms
