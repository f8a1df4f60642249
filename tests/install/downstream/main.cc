// A downstream program on the installed libraries: the inertial output at the neutral state (core)
// and the bundled recording (io). tests/install/install_test.sh checks what it prints.
#include <cstdio>
#include <exception>

#include "core/kinematics.h"
#include "core/parameters.h"
#include "io/data_paths.h"
#include "io/imu_import.h"

int main() {
  try {
    const cms::CmsParameters params = cms::DefaultParameters();
    // x_neutral() is inline: it reads q_neutral with this program's layout of CmsParameters, which
    // must be the library's.
    const cms::VecX x = params.x_neutral();
    const cms::VecY y = cms::InertialOutput(params, x, cms::VecU::Zero());
    std::printf("q_neutral");
    for (int i = 0; i < cms::kNumAxes; ++i) std::printf(" %.6f", x[i]);
    std::printf("\nspecific_force %.9f %.9f %.9f\n", y[0], y[1], y[2]);
    std::printf("angular_velocity %.9f %.9f %.9f\n", y[3], y[4], y[5]);
    std::printf("data_dir %s\n", cms::DataDir().c_str());
    const cms::Recording recording = cms::LoadBundledRecording(params.sample_time);
    std::printf("recording_samples %ld\n", static_cast<long>(recording.size()));
    std::printf("recording_mean_specific_force %.2f %.2f %.2f\n",
                recording.specific_force.col(0).mean(), recording.specific_force.col(1).mean(),
                recording.specific_force.col(2).mean());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cms_downstream: %s\n", e.what());
    return 1;
  }
  return 0;
}
