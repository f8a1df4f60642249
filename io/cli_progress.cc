// --progress, apart from cli.cc so that a program has the flag only if it reports progress (the
// linker takes this file from the cms_cli library only for a program that uses it).
#include <gflags/gflags.h>

#include "io/cli.h"

DEFINE_bool(progress, true, "a progress line on stderr, at most once a second (--progress=false: none)");

namespace cms::cli {

bool ProgressEnabled() { return FLAGS_progress; }

Progress::Progress(const char* program, double interval_s) : Progress(program, ProgressEnabled(), interval_s) {}

}  // namespace cms::cli
