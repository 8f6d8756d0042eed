/// \file interrupt.hpp
/// Ctrl-C (SIGINT) and SIGTERM during a long job: the handler only sets a
/// flag, and the job looks at it between steps. A render unwinds with an
/// Error, so its temp file is removed and the old output stays as it was
/// (util/atomic_file.hpp); a live session stops reading and ends its log
/// cleanly. Outside a scope the signals keep their usual effect (the process
/// ends at once).
#pragma once
#include <string>

namespace robodance::util {

/// Installs the flag-setting handlers for its lifetime, restoring the ones
/// before it (scopes nest). Clears the flag on entry.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  void (*old_int_)(int) = nullptr;
  void (*old_term_)(int) = nullptr;
};

/// Whether SIGINT or SIGTERM arrived in an InterruptScope.
bool interrupted();
/// Throws Error(what, "interrupted (SIGINT): nothing written, the old file is as it was") when interrupted().
void throw_if_interrupted(const std::string& what);

}  // namespace robodance::util
