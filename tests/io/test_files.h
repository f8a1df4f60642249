// Helpers for the io tests: scratch files in the test temp dir.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace cms {
namespace testing_io {

// A path unique to this process and `name` in GoogleTest's temp dir.
inline std::string ScratchPath(const std::string& name) {
  return ::testing::TempDir() + "cms_io_" + std::to_string(::getpid()) + "_" + name;
}

inline std::string WriteText(const std::string& name, const std::string& text) {
  const std::string path = ScratchPath(name);
  std::ofstream(path) << text;
  return path;
}

inline bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

// True if `text` contains `part`; prints both on failure.
inline ::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

}  // namespace testing_io
}  // namespace cms
