#include "online/presets.h"

#include <string>

#include "core/config.h"
#include "io/errors.h"

namespace cms {

std::vector<std::string> PresetNames() { return {"default", "two_plans", "one_plan48", "one_plan", "paper"}; }

std::string PresetConfigText(const std::string& name) {
  // The graded grids (docs/online.md, "The stage grid"): `fine` stages of 12 ms, then 48 ms, then
  // `coarse` stages of 96 ms, `horizon` in all; beta = 0.3, alpha = 0, the QP in the preparation.
  const auto graded = [](int fine, int coarse, int horizon) {
    return "stage_steps = 4\n"
           "horizon = " + std::to_string(horizon) + "\n"
           "fine_stages = " + std::to_string(fine) + "\n"
           "coarse_stages = " + std::to_string(coarse) + "\n"
           "coarse_stage_steps = 8\n"
           "tightening_steps = 8\n"
           "tightening_alpha = 0\n"
           "levenberg_marquardt = 0.3\n"
           "rti.advanced_step = 1\n"
           "rti.max_sqp_iterations = 1\n"
           "rti.first_plan_max_iterations = 1000\n";
  };
  // Two plans on 8.64 s: 48 x 12 ms, 48 x 48 ms, 60 x 96 ms and the second plan on the wrist's mirror
  // way, prepared on the second core, with beta = 0.01 while it is the second (docs/gap.md, "Two plans",
  // "The Levenberg-Marquardt term").
  const std::string two_plans = graded(48, 60, 156) +
                                "alternative_plan.enabled = 1\n"
                                "alternative_plan.parallel = 1\n"
                                "alternative_plan.levenberg_marquardt = 0.01\n";
  if (name == "default" || name == "two_plans") {
    // The built-in values (core/parameters.h, online/control_cycle.h, online/rti_controller.h), written
    // out: two plans, the exchange at the first compared cycle with a lead of the margin (docs/gap.md,
    // "The exchange's confirmations"); two_plans is the name the gap study measured them under.
    return two_plans + "alternative_plan.confirmations = 1\n";
  }
  // One plan; the second plan's keys at the values two plans were measured with on one plan's grids
  // (docs/gap.md, "Two plans": on one thread, the exchange at the first lower cycle), so that
  // `alternative_plan.enabled = 1` over these presets is that setup.
  const std::string one_plan = "alternative_plan.enabled = 0\n"
                               "alternative_plan.parallel = 0\n"
                               "alternative_plan.confirmations = 1\n";
  if (name == "one_plan48") {
    // 48 x 12 ms, 48 x 48 ms, 20 x 96 ms (4.8 s), one plan: for one core.
    return graded(48, 20, 116) + one_plan;
  }
  if (name == "one_plan") {
    // 16 x 12 ms, 56 x 48 ms, 20 x 96 ms (4.8 s), one plan: the setup the levers of docs/gap.md start from.
    return graded(16, 20, 92) + one_plan;
  }
  if (name == "paper") {
    return "stage_steps = 4\n"
           "horizon = 60\n"
           "fine_stages = 0\n"
           "coarse_stages = 0\n"
           "coarse_stage_steps = 8\n"
           "tightening_steps = 8\n"
           "tightening_alpha = 0.1\n"
           "levenberg_marquardt = 1\n"
           "rti.advanced_step = 0\n"
           "rti.max_sqp_iterations = 1\n"
           "rti.first_plan_max_iterations = 1\n" +  // the paper's RTI from the first sample on
           one_plan;
  }
  throw InputError("--preset=" + name + ": unknown preset (expected default, two_plans, one_plan48, one_plan or paper)");
}

void ApplyPreset(const std::string& name, CmsParameters* params, ControlCycleOptions* options) {
  ConfigFile config = ConfigFile::Parse(PresetConfigText(name), "preset " + name);
  ApplyConfig(config, params);
  ApplyControlCycleConfig(config, options);
  config.CheckAllUsed();
}

}  // namespace cms
