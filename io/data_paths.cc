#include "io/data_paths.h"

#include <cstdlib>

#ifndef CMS_DATA_DIR
#error "CMS_DATA_DIR must be defined by the build (io/CMakeLists.txt)"
#endif

namespace cms {

std::string DataDir() {
  const char* from_environment = std::getenv("CMS_DATA_DIR");
  if (from_environment != nullptr && from_environment[0] != '\0') return from_environment;
  return CMS_DATA_DIR;
}

std::string BundledRecordingPath() { return DataDir() + "/comma2k19_city_60s_imu.csv"; }

}  // namespace cms
