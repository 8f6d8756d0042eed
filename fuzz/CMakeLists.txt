# The fuzz harnesses (harness.hpp) as one library: the libFuzzer targets of
# the fuzz preset link it, and so does the replay test of every build
# (tests/fuzz/replay_test.cpp, which finds it as the "fuzz" layer's library).
add_library(robodance_fuzz STATIC harnesses.cpp audio.cpp text_formats.cpp beat_network.cpp)
target_include_directories(robodance_fuzz PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(robodance_fuzz PUBLIC robodance_audio robodance_beat robodance_robot robodance_learn robodance_dance
                      PRIVATE robodance_warnings)

if(NOT ROBODANCE_FUZZ)
  return()
endif()

# One libFuzzer executable per harness, and a short run of each as the ctest
# test fuzz.NAME (fuzz/run.sh: a scratch corpus seeded from fuzz/corpus/NAME
# and fuzz/regressions/NAME, so the checkout is never written). The ctest run
# is deterministic: a fixed seed and a fixed number of inputs per harness
# (about 12 s of each here, by bench/fuzz.sh's rates), so CI tries exactly
# the inputs that passed before the commit; new findings come from the long
# random runs of bench/fuzz.sh. A random run in CI once found a libsndfile
# hang in 8 s that 1.1 M executions here had missed, and failed a landing
# that no one could reproduce from its log.
set(ROBODANCE_FUZZ_HARNESSES audio_decoder:23000 live_pipe:28000 poses:54000 qtable_json:250000 qtable_csv:200000
    choreography:250000 live_log:230000 urdf:50000 beat_network:100000)
set(ROBODANCE_FUZZ_SECONDS 120 CACHE STRING "At most this many seconds for each ctest fuzz.NAME run")
add_custom_target(robodance_fuzzers)
foreach(entry ${ROBODANCE_FUZZ_HARNESSES})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 h)
  list(GET parts 1 runs)
  add_executable(fuzz_${h} fuzz_main.cpp)
  target_compile_definitions(fuzz_${h} PRIVATE ROBODANCE_FUZZ_HARNESS=${h})
  target_compile_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${h} PRIVATE robodance_fuzz robodance_warnings)
  add_dependencies(robodance_fuzzers fuzz_${h})
  add_test(NAME fuzz.${h}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:fuzz_${h}> ${h} ${ROBODANCE_FUZZ_SECONDS}
                   ${CMAKE_CURRENT_BINARY_DIR}/runs/${h} ${runs})
  # libFuzzer's own limit is per input; this one catches a run that hangs outside it.
  set_tests_properties(fuzz.${h} PROPERTIES TIMEOUT 300)
endforeach()
