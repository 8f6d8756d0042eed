/// \file warning.hpp
/// The library's one way to say something went wrong without failing (an
/// overrun on a live input, say): warn() hands the message to a sink the
/// program owns. The command line installs its own (src/cli/main.cpp); a
/// program that installs none gets the default, one line on stderr:
/// "robodance: MESSAGE".
///
/// Thread-safe: warn() may be called from any thread, set_warning_sink() at
/// any time (a warning already being delivered finishes with the old sink).
/// The sink runs on the warning's thread; it must not throw.
#pragma once
#include <functional>
#include <string_view>

namespace robodance::util {

using WarningSink = std::function<void(std::string_view message)>;

/// Installs `sink` (an empty one restores the default) and returns the previous
/// one (empty when it was the default).
WarningSink set_warning_sink(WarningSink sink);

/// Delivers one warning (a line without the trailing newline) to the sink.
void warn(std::string_view message);

}  // namespace robodance::util
