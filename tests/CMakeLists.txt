# One test executable per *_test.cpp, mirroring src/ (tests/beat/tempo_test.cpp
# tests src/beat/paper/tempo.cpp), linked to its own layer only. Tests find the
# development material through ROBODANCE_SHARED_DIR (../shared beside the
# checkout) and skip, saying why, when it is absent.
include(GoogleTest)
set(ROBODANCE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The development material (corpus, reference URDF)")

add_library(robodance_testlib STATIC support/test_support.cpp support/child_process.cpp support/jack_device.cpp)
target_include_directories(robodance_testlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(robodance_testlib PUBLIC GTest::gtest GTest::gmock robodance_warnings)
target_compile_definitions(robodance_testlib PUBLIC
  ROBODANCE_SHARED_DIR="${ROBODANCE_SHARED_DIR}"
  ROBODANCE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ROBODANCE_CLI="$<TARGET_FILE:robodance>")

file(GLOB_RECURSE ROBODANCE_TESTS CONFIGURE_DEPENDS */*_test.cpp)
foreach(src ${ROBODANCE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(layer ${dir} NAME)
  string(REGEX REPLACE "_test$" "" short ${name})
  set(target test_${layer}_${short})
  if(NOT layer STREQUAL "cli" AND NOT TARGET robodance_${layer})
    continue()  # an optional layer (MuJoCo, ROS) that this build does not have
  endif()
  add_executable(${target} ${src})
  if(layer STREQUAL "cli")
    target_link_libraries(${target} PRIVATE robodance_testlib robodance_all GTest::gtest_main)
    add_dependencies(${target} robodance)
  else()
    target_link_libraries(${target} PRIVATE robodance_testlib robodance_${layer} GTest::gtest_main)
  endif()
  if(layer STREQUAL "audio")  # fixtures in every format are written with libsndfile itself
    target_link_libraries(${target} PRIVATE PkgConfig::SNDFILE)
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src/audio)  # its internal parts (the spool) too
  endif()
  if(layer STREQUAL "render")  # the renderer's own parts (Offscreen, the framing camera) are tested too
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src/render)
  endif()
  if(layer STREQUAL "robot")  # the reference-URDF check parses the URDF independently
    target_link_libraries(${target} PRIVATE urdfdom::urdfdom_model)
  endif()
  if(layer STREQUAL "robot_ros")  # the backend is tested against the simulated robot; ROS headers need C++17
    target_link_libraries(${target} PRIVATE robodance_sim_robot)
    set_target_properties(${target} PROPERTIES CXX_STANDARD 17)
    if(short STREQUAL "learn")  # learning over ROS vs the kinematic backend
      target_link_libraries(${target} PRIVATE robodance_learn)
    endif()
    if(short STREQUAL "names")  # ROS arguments through the command line
      add_dependencies(${target} robodance)
    endif()
    if(short STREQUAL "live")  # the live dancer over ROS: no ROS header, the project's C++20
      target_link_libraries(${target} PRIVATE robodance_dance)
      set_target_properties(${target} PROPERTIES CXX_STANDARD 20)
    endif()
    # Real-time tests (20 ms beat deadlines): never beside another test on 2 cores.
    gtest_discover_tests(${target} TEST_PREFIX "${layer}." DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)
    continue()
  endif()
  if(short STREQUAL "live_device")
    # A private JACK server each (its own name), parallel with the other tests
    # but one at a time among themselves: JACK keeps one registry of servers
    # per machine (/dev/shm), which a killed server's restart-and-stop cleans
    # (a parallel run failed once, likely so; not reproduced alone). Real time: a
    # generous limit on a loaded machine.
    gtest_discover_tests(${target} TEST_PREFIX "${layer}." DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS jack TIMEOUT 600 RESOURCE_LOCK jack_registry)
    continue()
  endif()
  gtest_discover_tests(${target} TEST_PREFIX "${layer}." DISCOVERY_TIMEOUT 60)
endforeach()

# The layering (scripts/check_layers.py): no source or header of src/ and
# include/ includes a layer its library does not link; and the check, on a
# planted tree with one upward include, fails saying so.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering.NoUpwardIncludes
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --root ${PROJECT_SOURCE_DIR})
add_test(NAME layering.CheckFailsOnUpwardInclude
         COMMAND ${CMAKE_COMMAND} -DPYTHON=${Python3_EXECUTABLE}
                 -DSCRIPT=${PROJECT_SOURCE_DIR}/scripts/check_layers.py
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/layering_planted -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_fails.cmake)
