// Named setups of the online controller (docs/online.md, "Presets"), applied before a user's config
// file (whose keys then override them):
//   default  the built-in setup: the paper's grid (N = 60 uniform stages of 48 ms) with the QP in
//            the preparation (advanced step, docs/online.md "Advanced-step feedback");
//   paper    the paper's Sec. VII controller: the same grid, the QP in the feedback phase (the
//            real-time iteration of Sec. III-D as published).
#pragma once

#include <string>
#include <vector>

#include "core/parameters.h"
#include "online/control_cycle.h"

namespace cms {

// "default", "paper".
std::vector<std::string> PresetNames();
// The preset's config keys (core/config.h syntax). Throws InputError naming --preset and the names
// for an unknown one.
std::string PresetConfigText(const std::string& name);
// Applies the preset's keys to the parameters and the control cycle's options (core keys, rti.*).
// Throws InputError for an unknown name.
void ApplyPreset(const std::string& name, CmsParameters* params, ControlCycleOptions* options);

}  // namespace cms
