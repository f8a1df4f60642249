#include "online/presets.h"

#include <string>

#include "core/config.h"
#include "io/errors.h"

namespace cms {

std::vector<std::string> PresetNames() { return {"default", "paper", "two_plans"}; }

std::string PresetConfigText(const std::string& name) {
  // The default's graded grid (16 x 12 ms, 56 x 48 ms, then coarse stages of 96 ms) with its weights
  // and the QP in the preparation; `coarse` of 96 ms set the horizon's length.
  const auto graded = [](int coarse) {
    return "stage_steps = 4\n"
           "horizon = " + std::to_string(72 + coarse) + "\n"
           "fine_stages = 16\n"
           "coarse_stages = " + std::to_string(coarse) + "\n"
           "coarse_stage_steps = 8\n"
           "tightening_steps = 8\n"
           "tightening_alpha = 0\n"
           "levenberg_marquardt = 0.3\n"
           "rti.advanced_step = 1\n"
           "rti.max_sqp_iterations = 1\n";
  };
  if (name == "default") {
    // The built-in values (core/parameters.h, online/rti_controller.h), written out: 4.8 s.
    return graded(20) + "alternative_plan.enabled = 0\n";
  }
  if (name == "two_plans") {
    // 60 coarse stages (8.64 s) and the second plan on the wrist's mirror way, prepared on the second core,
    // with beta = 0.01 while it is the second (docs/gap.md, "The Levenberg-Marquardt term").
    return graded(60) +
           "alternative_plan.enabled = 1\nalternative_plan.parallel = 1\nalternative_plan.levenberg_marquardt = 0.01\n";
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
           "alternative_plan.enabled = 0\n";
  }
  throw InputError("--preset=" + name + ": unknown preset (expected default, paper or two_plans)");
}

void ApplyPreset(const std::string& name, CmsParameters* params, ControlCycleOptions* options) {
  ConfigFile config = ConfigFile::Parse(PresetConfigText(name), "preset " + name);
  ApplyConfig(config, params);
  ApplyControlCycleConfig(config, options);
  config.CheckAllUsed();
}

}  // namespace cms
