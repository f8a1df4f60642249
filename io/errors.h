// Error types for bad user input (files, flags, data). Tools catch cms::InputError at the top and exit
// with code 2; the message alone must tell the user what to fix (file, and for CSV line and column).
#pragma once

#include <stdexcept>
#include <string>

namespace cms {

// Bad input from the user: a missing or malformed file, an inconsistent signal, an unknown flag value.
// The message names the file (and, for text files, the line and column) it refers to.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace cms
