/// \file read_file.hpp
/// The one way the library reads a whole input file (pose files, Q tables,
/// choreographies, session logs, URDFs, network weights). A path may be a
/// pipe, a device or a symlink: the bytes are read once (a pipe gives them
/// only once) and never more than a cap, so /dev/zero or /dev/urandom given
/// as a pose file is a one-line error, not a read that never ends.
#pragma once
#include <cstddef>
#include <string>
#include <string_view>

namespace robodance::util {

/// The file's bytes. `what` names the kind of file in errors, `max_bytes`
/// is the most any such file could hold. Throws Error(path, problem):
///   "is a directory, not a pose file", "cannot open the pose file (No such
///   file or directory)", "more than 1 MiB: not a pose file", "read error (...)".
std::string read_file(const std::string& path, std::string_view what, std::size_t max_bytes);

}  // namespace robodance::util
