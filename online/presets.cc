#include "online/presets.h"

#include "core/config.h"
#include "io/errors.h"

namespace cms {

std::vector<std::string> PresetNames() { return {"default", "paper", "two_plans"}; }

std::string PresetConfigText(const std::string& name) {
  if (name == "default") {
    // The built-in values (core/parameters.h, online/rti_controller.h), written out.
    return "stage_steps = 4\n"
           "horizon = 92\n"
           "fine_stages = 16\n"
           "coarse_stages = 20\n"
           "coarse_stage_steps = 8\n"
           "tightening_steps = 8\n"
           "tightening_alpha = 0\n"
           "levenberg_marquardt = 0.01\n"
           "rti.advanced_step = 1\n"
           "rti.max_sqp_iterations = 1\n"
           "alternative_plan.enabled = 0\n";
  }
  if (name == "two_plans") {
    // The default's grid with 60 coarse stages (8.64 s) and the second plan on the wrist's mirror way,
    // prepared on the second core.
    return "stage_steps = 4\n"
           "horizon = 132\n"
           "fine_stages = 16\n"
           "coarse_stages = 60\n"
           "coarse_stage_steps = 8\n"
           "tightening_steps = 8\n"
           "tightening_alpha = 0\n"
           "levenberg_marquardt = 0.01\n"
           "rti.advanced_step = 1\n"
           "rti.max_sqp_iterations = 1\n"
           "alternative_plan.enabled = 1\n"
           "alternative_plan.parallel = 1\n";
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
