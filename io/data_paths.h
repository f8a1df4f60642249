// Where the project's bundled data (data/) lives, so tools can default to the shipped real recording.
#pragma once

#include <string>

namespace cms {

// The data/ folder, the first of (docs/install.md, "How the programs find their data"):
//   1. $CMS_DATA_DIR, if set and not empty (not checked: a wrong folder fails where a file is read);
//   2. the installed data next to the running program: <folder of /proc/self/exe>/../share/
//      cms_motion_cueing/data (the relative part as installed, cmake/CmsInstall.cmake), if that folder
//      exists; this is how installed programs (cmake --install, the .deb) find it;
//   3. the source tree's data/, compiled in at build time: programs and tests in the build tree.
std::string DataDir();

// data/comma2k19_city_60s_imu.csv: a real 60 s city drive (comma2k19, MIT, see data/LICENSE.comma2k19),
// IMU in the FRD frame, accelerometer kind; import it with cms::ImportImuCsv or LoadBundledRecording.
std::string BundledRecordingPath();

}  // namespace cms
