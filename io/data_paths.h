// Where the project's bundled data (data/) lives, so tools can default to the shipped real recording.
#pragma once

#include <string>

namespace cms {

// The data/ folder: $CMS_DATA_DIR if set, else the source tree's data/ compiled in at build time.
std::string DataDir();

// data/comma2k19_city_60s_imu.csv: a real 60 s city drive (comma2k19, MIT, see data/LICENSE.comma2k19),
// IMU in the FRD frame, accelerometer kind; import it with cms::ImportImuCsv or LoadBundledRecording.
std::string BundledRecordingPath();

}  // namespace cms
