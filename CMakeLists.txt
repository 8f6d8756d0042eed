cmake_minimum_required(VERSION 3.25)
project(robodance VERSION 0.1.0 DESCRIPTION "A robot that learns to dance to any music" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ProjectOptions)
include(Dependencies)

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/robodance/version.hpp @ONLY)

if(ROBODANCE_BUILD_TESTS OR ROBODANCE_FUZZ)
  enable_testing()
endif()
add_subdirectory(src)
add_subdirectory(train)
add_subdirectory(fuzz)  # the harnesses; their libFuzzer targets only with ROBODANCE_FUZZ
if(ROBODANCE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(ROBODANCE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(ROBODANCE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

include(Install)
