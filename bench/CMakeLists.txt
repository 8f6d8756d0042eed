# Benchmarks: programs that print tables (run through bench/*.sh). Each
# bench/<name>_bench.cpp becomes robodance_bench_<name>, linked to everything.
file(GLOB ROBODANCE_BENCHES CONFIGURE_DEPENDS *_bench.cpp)
foreach(src ${ROBODANCE_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_bench$" "" short ${name})
  if(short MATCHES "^(mujoco_|render)" AND NOT TARGET robodance_render)
    continue()  # this build has no MuJoCo
  endif()
  add_executable(robodance_bench_${short} ${src})
  target_link_libraries(robodance_bench_${short} PRIVATE robodance_all robodance_warnings)
  if(benchmark_FOUND)
    target_link_libraries(robodance_bench_${short} PRIVATE benchmark::benchmark)
  endif()
  if(short STREQUAL "render")  # also times the renderer alone (src/render/offscreen.hpp)
    target_include_directories(robodance_bench_${short} PRIVATE ${PROJECT_SOURCE_DIR}/src/render)
  endif()
  set_target_properties(robodance_bench_${short} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
