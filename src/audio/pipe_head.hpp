// The judgement of a pipe's first MiB (spool.hpp): whether to read the rest.
#pragma once
#include <string>

namespace robodance::audio::detail {

/// Returns when the spool's start, at `partial`, is audio or may be (it starts
/// as a container libsndfile reads, FFmpeg's probe takes it, or libsndfile
/// opens it); else throws Error(name, "not an audio file libsndfile can read
/// (...)"), the message the same bytes in a file get.
void check_pipe_head(const std::string& partial, const std::string& name);

}  // namespace robodance::audio::detail
