#include "online/presets.h"

#include "core/config.h"
#include "io/errors.h"

namespace cms {

std::vector<std::string> PresetNames() { return {"default", "paper"}; }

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
           "rti.max_sqp_iterations = 1\n";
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
           "rti.max_sqp_iterations = 1\n";
  }
  throw InputError("--preset=" + name + ": unknown preset (expected default or paper)");
}

void ApplyPreset(const std::string& name, CmsParameters* params, ControlCycleOptions* options) {
  ConfigFile config = ConfigFile::Parse(PresetConfigText(name), "preset " + name);
  ApplyConfig(config, params);
  ApplyControlCycleConfig(config, options);
  config.CheckAllUsed();
}

}  // namespace cms
