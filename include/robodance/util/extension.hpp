/// \file extension.hpp
/// A file's kind by its name's extension, as users type it: Q.CSV is CSV.
#pragma once
#include <string>
#include <string_view>

namespace robodance::util {

/// Whether `path` ends in `ext` (".csv"), whatever the case.
bool has_extension(const std::string& path, std::string_view ext);

}  // namespace robodance::util
