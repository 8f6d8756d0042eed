# Every option of the build lives here.
option(ROBODANCE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ROBODANCE_BUILD_BENCH "Build the benchmarks" ON)
option(ROBODANCE_BUILD_EXAMPLES "Build the example programs" ON)
option(ROBODANCE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ROBODANCE_SANITIZE_THREAD "Build with ThreadSanitizer (the tsan preset, clang-14)" OFF)
option(ROBODANCE_WERROR "Treat warnings as errors" OFF)
option(ROBODANCE_FUZZ "Build the libFuzzer harnesses (fuzz/; clang only)" OFF)

add_library(robodance_warnings INTERFACE)
target_compile_options(robodance_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
  $<$<BOOL:${ROBODANCE_WERROR}>:-Werror>)

# No code of ours reads errno after a math call; without this flag GCC must
# keep every std::sqrt scalar (a branch to set errno), which stops the
# simulator's servo loop from vectorising (src/robot/kinematic_backend.cpp).
add_compile_options(-fno-math-errno)
# Nor does any code of ours trap on floating-point exceptions. Without this
# flag GCC may not compute a value a branch would skip (a square root, a
# product), so a loop with a ?: stays scalar, as the multifeature onset
# detector's per-bin loop did. Results are unchanged: it permits no
# reassociation and no change of rounding.
add_compile_options(-fno-trapping-math)

if(ROBODANCE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ROBODANCE_SANITIZE_THREAD)
  # TSan's shadow memory cannot coexist with ASan's in one process.
  if(ROBODANCE_SANITIZE)
    message(FATAL_ERROR "ROBODANCE_SANITIZE and ROBODANCE_SANITIZE_THREAD cannot both be ON")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# libFuzzer's coverage hooks and both sanitizers on everything; the harness
# executables add -fsanitize=fuzzer, which links libFuzzer's main (fuzz/).
if(ROBODANCE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ROBODANCE_FUZZ needs clang (libFuzzer): configure with the fuzz preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
