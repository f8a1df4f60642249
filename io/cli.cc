#include "io/cli.h"

#include <gflags/gflags.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#ifndef CMS_VERSION
#error "CMS_VERSION must be defined (io/CMakeLists.txt: the project's version)"
#endif
#ifndef CMS_SOURCE_DIR
#error "CMS_SOURCE_DIR must be defined (io/CMakeLists.txt: the project's source directory)"
#endif

namespace cms::cli {
namespace {

// Empty if value parses whole as a flag of this type, else the reason.
std::string CheckValue(const std::string& type, const std::string& value) {
  if (type == "string") return "";
  if (type == "bool") {
    for (const char* ok : {"true", "false", "1", "0", "yes", "no", "t", "f", "y", "n"}) {
      if (value == ok) return "";
    }
    return "is not a boolean";
  }
  if (value.empty()) return "is empty";
  char* end = nullptr;
  errno = 0;
  if (type == "double") {
    const double d = std::strtod(value.c_str(), &end);
    if (*end != '\0' || !std::isfinite(d)) return "is not a finite number";
    return "";
  }
  const bool is_unsigned = type == "uint32" || type == "uint64";
  if (is_unsigned && value[0] == '-') return "is not an unsigned integer";
  const long long n = std::strtoll(value.c_str(), &end, 10);
  if (*end != '\0' || errno == ERANGE) return "is not an integer";
  if ((type == "int32" && (n < INT32_MIN || n > INT32_MAX)) || (type == "uint32" && n > UINT32_MAX)) {
    return "is out of range";
  }
  return "";
}

bool IsHelp(const std::string& name) { return name == "help" || name == "helpshort" || name == "helpfull"; }

// The flag name of an argument "-name", "--name" or "--name=value" ("" for a non-flag).
std::string FlagName(const char* arg) {
  if (arg[0] != '-') return "";
  const char* body = arg + (arg[1] == '-' ? 2 : 1);
  return std::string(body, std::strcspn(body, "="));
}

// The flags of the program itself (defined in the project's sources), or all with `all`.
void PrintHelp(const char* program, bool all) {
  const std::string usage = gflags::ProgramUsage();
  if (usage.rfind("Warning: SetUsageMessage() never called", 0) == 0) {
    std::printf("%s\n", program);
  } else {
    std::printf("%s\n", usage.c_str());
  }
  std::vector<gflags::CommandLineFlagInfo> flags;
  gflags::GetAllFlags(&flags);
  const std::string source_dir = std::string(CMS_SOURCE_DIR) + "/";
  // The program's own flags first, then the shared ones of io/cli*.cc (--progress).
  std::stable_partition(flags.begin(), flags.end(), [](const gflags::CommandLineFlagInfo& f) {
    return f.filename.find("/io/cli") == std::string::npos;
  });
  std::printf("\nFlags:\n");
  for (const gflags::CommandLineFlagInfo& f : flags) {
    if (!all && f.filename.rfind(source_dir, 0) != 0) continue;
    std::string type = f.type;
    std::transform(type.begin(), type.end(), type.begin(), [](unsigned char c) { return std::toupper(c); });
    // A description that states its default, and an empty string, need no "(default: ...)".
    std::string value = f.default_value;
    if (f.type == "double") {
      char shortest[32];
      std::snprintf(shortest, sizeof(shortest), "%g", std::strtod(value.c_str(), nullptr));
      value = shortest;
    } else if (f.type == "string") {
      value = "\"" + value + "\"";
    }
    std::string default_text;
    if (f.description.find("default") == std::string::npos && !(f.type == "string" && f.default_value.empty())) {
      default_text = " (default: " + value + ")";
    }
    std::printf("  --%s=%s  %s%s\n", f.name.c_str(), type.c_str(), f.description.c_str(), default_text.c_str());
  }
  std::printf("  --help  this message (--helpfull: with the libraries' flags)\n");
  std::printf("  --version  the version of the program\n");
  std::printf("\nExit codes: 0 success, 1 the job failed, 2 bad input (docs/cli.md).\n");
}

}  // namespace

const char* Version() { return CMS_VERSION; }

bool PrintVersionIfAsked(const char* program, int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--") == 0) break;
    if (FlagName(argv[i]) == "version") {
      std::printf("%s %s\n", program, Version());
      return true;
    }
  }
  return false;
}

bool ParseFlags(const char* program, int* argc, char*** argv) {
  const auto fail = [&](const std::string& message) {
    std::fprintf(stderr, "%s: %s\n", program, message.c_str());
    return false;
  };
  // --help and --version win over everything else on the line.
  for (int i = 1; i < *argc; ++i) {
    const std::string arg = (*argv)[i];
    if (arg == "--") break;
    const std::string name = FlagName(arg.c_str());
    if (arg == "-h" || IsHelp(name)) {
      PrintHelp(program, name == "helpfull");
      std::fflush(stdout);
      std::exit(kExitOk);
    }
    if (name == "version") {
      std::printf("%s %s\n", program, Version());
      std::fflush(stdout);
      std::exit(kExitOk);
    }
  }
  for (int i = 1; i < *argc; ++i) {
    const std::string arg = (*argv)[i];
    if (arg.size() < 2 || arg[0] != '-') return fail("unexpected argument '" + arg + "' (see --help)");
    const std::string body = arg.substr(arg[1] == '-' ? 2 : 1);
    const size_t equals = body.find('=');
    std::string name = body.substr(0, equals);
    gflags::CommandLineFlagInfo info;
    bool negated = false;
    if (!gflags::GetCommandLineFlagInfo(name.c_str(), &info)) {
      // --noname for a boolean --name.
      if (name.rfind("no", 0) == 0 && gflags::GetCommandLineFlagInfo(name.substr(2).c_str(), &info) &&
          info.type == "bool" && equals == std::string::npos) {
        negated = true;
      } else {
        return fail("unknown flag --" + name + " (see --help)");
      }
    }
    if (negated || (info.type == "bool" && equals == std::string::npos)) continue;
    std::string value;
    if (equals != std::string::npos) {
      value = body.substr(equals + 1);
    } else if (i + 1 < *argc) {
      value = (*argv)[++i];
    } else {
      return fail("--" + name + " needs a value (--" + name + "=...)");
    }
    const std::string why = CheckValue(info.type, value);
    if (!why.empty()) return fail("--" + name + ": '" + value + "' " + why);
  }
  gflags::ParseCommandLineFlags(argc, argv, true);
  return true;
}

// Progress(program, interval_s), which reads --progress, is in cli_progress.cc.
Progress::Progress(const char* program, bool enabled, double interval_s)
    : program_(program), enabled_(enabled), interval_s_(interval_s), start_(Clock::now()), last_(start_) {}

bool Progress::Due(bool force) {
  if (!enabled_) return false;
  const Clock::time_point now = Clock::now();
  if (!force && std::chrono::duration<double>(now - last_).count() < interval_s_) return false;
  last_ = now;
  return true;
}

void Progress::Print(const char* format, ...) const {
  if (!enabled_) return;
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof(text), format, args);
  va_end(args);
  std::fprintf(stderr, "%s: %s\n", program_, text);
}

double Progress::Elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

}  // namespace cms::cli
