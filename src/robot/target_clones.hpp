// The attribute that gives a hot loop (servo.cpp, trajectory.cpp) an AVX2
// clone beside the default, chosen at load time (not installed).
//
// The choice is an ifunc, whose resolver the dynamic loader calls while it
// relocates the program, before any sanitizer runtime has started. Under
// ThreadSanitizer the resolver is instrumented like any function (GCC 12 and
// clang 14 alike; no attribute turns that off) and its first call into the
// runtime segfaults, so every test dies before main(). A TSan build takes the
// default code only.
#pragma once

#if defined(__SANITIZE_THREAD__)
#define ROBODANCE_NO_TARGET_CLONES 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define ROBODANCE_NO_TARGET_CLONES 1
#endif
#endif

#ifdef ROBODANCE_NO_TARGET_CLONES
#define ROBODANCE_TARGET_CLONES
#else
#define ROBODANCE_TARGET_CLONES gnu::target_clones("avx2", "default")
#endif
