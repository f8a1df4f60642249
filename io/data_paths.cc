#include "io/data_paths.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <vector>

#ifndef CMS_DATA_DIR
#error "CMS_DATA_DIR must be defined by the build (io/CMakeLists.txt)"
#endif
#ifndef CMS_DATA_DIR_FROM_BINDIR
#error "CMS_DATA_DIR_FROM_BINDIR must be defined by the build (io/CMakeLists.txt)"
#endif

namespace cms {
namespace {

bool IsDirectory(const std::string& path) {
  struct stat info;
  return ::stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode);
}

// The folder of the running program (symlinks resolved by the kernel), or "" if unknown.
std::string ExecutableDirectory() {
  std::vector<char> buffer(4096);
  const ssize_t length = ::readlink("/proc/self/exe", buffer.data(), buffer.size());
  if (length <= 0 || static_cast<size_t>(length) >= buffer.size()) return "";
  const std::string path(buffer.data(), static_cast<size_t>(length));
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

}  // namespace

std::string DataDir() {
  const char* from_environment = std::getenv("CMS_DATA_DIR");
  if (from_environment != nullptr && from_environment[0] != '\0') return from_environment;
  const std::string executable_directory = ExecutableDirectory();
  if (!executable_directory.empty()) {
    const std::string installed = executable_directory + "/" + CMS_DATA_DIR_FROM_BINDIR;
    if (IsDirectory(installed)) return installed;
  }
  return CMS_DATA_DIR;
}

std::string BundledRecordingPath() { return DataDir() + "/comma2k19_city_60s_imu.csv"; }

}  // namespace cms
