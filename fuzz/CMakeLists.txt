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
# and fuzz/regressions/NAME, so the checkout is never written).
set(ROBODANCE_FUZZ_HARNESSES audio_decoder live_pipe poses qtable_json qtable_csv choreography live_log urdf beat_network)
set(ROBODANCE_FUZZ_SECONDS 20 CACHE STRING "Seconds each ctest fuzz.NAME test fuzzes for")
add_custom_target(robodance_fuzzers)
foreach(h ${ROBODANCE_FUZZ_HARNESSES})
  add_executable(fuzz_${h} fuzz_main.cpp)
  target_compile_definitions(fuzz_${h} PRIVATE ROBODANCE_FUZZ_HARNESS=${h})
  target_compile_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${h} PRIVATE robodance_fuzz robodance_warnings)
  add_dependencies(robodance_fuzzers fuzz_${h})
  add_test(NAME fuzz.${h}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:fuzz_${h}> ${h} ${ROBODANCE_FUZZ_SECONDS}
                   ${CMAKE_CURRENT_BINARY_DIR}/runs/${h})
  # libFuzzer's own limit is per input; this one catches a run that hangs outside it.
  set_tests_properties(fuzz.${h} PROPERTIES TIMEOUT 300)
endforeach()
