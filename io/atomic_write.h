// Atomic file output: a writer fills a temporary file next to the target, which is renamed onto the
// target only when the writer returns normally, so a failure never leaves a half-written file under
// the target name (rename(2) within one directory is atomic on POSIX).
#pragma once

#include <functional>
#include <string>

namespace cms {

// The temporary path used for `path`: "<path>.tmp.<pid>" (same directory, so rename is atomic).
std::string TemporaryPathFor(const std::string& path);

// Calls write(tmp_path), which must create and close tmp_path, then renames tmp_path to path.
// If write throws, or the rename fails, tmp_path is removed and the exception propagates (a failed
// rename throws cms::InputError naming path). An existing file at path is replaced only on success.
void WriteFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write);

}  // namespace cms
