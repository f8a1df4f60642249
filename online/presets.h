// Named setups of the online controller (docs/online.md, "Presets"), applied before a user's config
// file (whose keys then override them):
//   default    the built-in values: two plans (docs/online.md, "Two plans") on a graded grid of N = 156
//              stages (48 x 12 ms, 48 x 48 ms, 60 x 96 ms: 8.64 s), beta = 0.3 (0.01 for the second plan),
//              no tightening (alpha = 0), the QP in the preparation (advanced step, docs/online.md
//              "Advanced-step feedback"), the second plan prepared on a worker thread (the second core);
//              chosen from the gap study (docs/gap.md);
//   two_plans  the same keys (the name the gap study measured them under);
//   one_plan48 one plan on 48 x 12 ms, 48 x 48 ms, 20 x 96 ms (N = 116, 4.8 s), for
//              a machine without a free second core;
//   one_plan   16 x 12 ms, 56 x 48 ms, 20 x 96 ms (N = 92, 4.8 s), one plan: the setup the levers of
//              docs/gap.md start from;
//   paper      the paper's Sec. VII controller: N = 60 uniform stages of 48 ms (2.88 s), beta = 1,
//              alpha = 0.1 over N_tight = 8, the QP in the feedback phase (the real-time iteration of
//              Sec. III-D as published).
#pragma once

#include <string>
#include <vector>

#include "core/parameters.h"
#include "online/control_cycle.h"

namespace cms {

// "default", "two_plans", "one_plan48", "one_plan", "paper".
std::vector<std::string> PresetNames();
// The preset's config keys (core/config.h syntax). Throws InputError naming --preset and the names
// for an unknown one.
std::string PresetConfigText(const std::string& name);
// Applies the preset's keys to the parameters and the control cycle's options (core keys, rti.*).
// Throws InputError for an unknown name.
void ApplyPreset(const std::string& name, CmsParameters* params, ControlCycleOptions* options);

}  // namespace cms
