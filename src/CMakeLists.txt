# The core library: one static library per layer, data flowing one way
#   util -> audio -> beat -> robot -> learn -> dance   (cli/ is the command on top)
# (util: the few helpers every layer shares, such as atomic file writes)
# Each layer links only the layers below it, so an include of a higher layer
# fails to link: the layering is enforced by the build, not by review. One
# that still links (header-only, or both linked into the program) fails the
# test layering.NoUpwardIncludes (scripts/check_layers.py, which holds the
# same table of who links whom: change both together).
function(robodance_layer name)
  cmake_parse_arguments(L "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${name}/*.cpp)
  if(NOT srcs)  # a layer still being written: keep the build configurable
    set(srcs ${PROJECT_SOURCE_DIR}/cmake/empty.cpp)
  endif()
  add_library(robodance_${name} STATIC ${srcs})
  add_library(robodance::${name} ALIAS robodance_${name})
  target_include_directories(robodance_${name}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
           $<INSTALL_INTERFACE:include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(robodance_${name} PUBLIC ${L_DEPS} PRIVATE ${L_PRIVATE_DEPS} $<BUILD_INTERFACE:robodance_warnings>)
  set_target_properties(robodance_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  set(ROBODANCE_LAYERS ${ROBODANCE_LAYERS} robodance_${name} PARENT_SCOPE)
endfunction()

robodance_layer(util)
robodance_layer(audio DEPS robodance_util PRIVATE_DEPS PkgConfig::SNDFILE PkgConfig::SAMPLERATE PkgConfig::PORTAUDIO
                PkgConfig::AVFORMAT)
robodance_layer(beat  DEPS robodance_audio Threads::Threads
                PRIVATE_DEPS PkgConfig::FFTW3F Eigen3::Eigen nlohmann_json::nlohmann_json)
# The shipped beat networks (data/beat_tcn*.rdnn, see train/) compiled into
# the beat layer; without a file the learned method says so when asked for.
function(robodance_embed_model file function)
  set(model ${PROJECT_SOURCE_DIR}/data/${file})
  set(cpp ${PROJECT_BINARY_DIR}/generated/${function}.cpp)
  set(deps ${PROJECT_SOURCE_DIR}/cmake/EmbedFile.cmake)
  if(EXISTS ${model})
    list(APPEND deps ${model})
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${model})
  add_custom_command(OUTPUT ${cpp}
    COMMAND ${CMAKE_COMMAND} -DIN=${model} -DOUT=${cpp} -DNAME=${function} -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFile.cmake
    DEPENDS ${deps} COMMENT "Embedding ${file}")
  target_sources(robodance_beat PRIVATE ${cpp})
endfunction()
robodance_embed_model(beat_tcn.rdnn builtin_network_bytes)
robodance_embed_model(beat_tcn_causal.rdnn builtin_causal_network_bytes)
robodance_layer(robot DEPS robodance_util Eigen3::Eigen PRIVATE_DEPS urdfdom::urdfdom_model)
# Where baxter() finds its meshes (data/baxter_meshes): the build tree's
# source folder, or the install's share/robodance (see baxter_mesh_dir()).
include(GNUInstallDirs)
target_compile_definitions(robodance_robot PRIVATE ROBODANCE_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                                   ROBODANCE_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/robodance")
robodance_layer(learn DEPS robodance_robot PRIVATE_DEPS nlohmann_json::nlohmann_json)
robodance_layer(dance DEPS robodance_beat robodance_learn nlohmann_json::nlohmann_json PRIVATE_DEPS PkgConfig::CAIRO)

# The layers installed for other projects; the optional backends below are
# used by the command and the tests (they need MuJoCo / ROS at the user's end).
set(ROBODANCE_CORE_LAYERS ${ROBODANCE_LAYERS})

if(ROBODANCE_HAVE_MUJOCO)
  robodance_layer(robot_mujoco DEPS robodance_robot robodance::mujoco)
  if(ROBODANCE_HAVE_VIDEO)
    robodance_layer(render DEPS robodance_dance robodance_robot_mujoco PRIVATE_DEPS ${CMAKE_DL_LIBS} PkgConfig::CAIRO)
    target_include_directories(robodance_render PRIVATE ${ROBODANCE_GL_INCLUDE_DIRS})
  endif()
endif()

include(RosMessages)  # optional ROS 1 bridge: sets ROBODANCE_HAVE_ROS (ROBODANCE_ROS=AUTO|ON|OFF)
if(ROBODANCE_HAVE_ROS)
  robodance_layer(robot_ros DEPS robodance_robot Threads::Threads)
  robodance_use_ros(robodance_robot_ros)       # generated control_msgs + roscpp/actionlib, C++17
  robodance_layer(sim_robot DEPS robodance_robot_ros)
  robodance_use_ros(robodance_sim_robot)
endif()

# Everything, for users of the library: target_link_libraries(app robodance::robodance)
add_library(robodance_core INTERFACE)
add_library(robodance::robodance ALIAS robodance_core)
set_target_properties(robodance_core PROPERTIES EXPORT_NAME robodance)  # robodance::robodance once installed
target_link_libraries(robodance_core INTERFACE ${ROBODANCE_CORE_LAYERS})
set(ROBODANCE_CORE_LAYERS ${ROBODANCE_CORE_LAYERS} PARENT_SCOPE)
# Everything this build has, optional backends included: the command, tests, benchmarks.
add_library(robodance_all INTERFACE)
target_link_libraries(robodance_all INTERFACE ${ROBODANCE_LAYERS})
if(ROBODANCE_HAVE_ROS)
  target_compile_definitions(robodance_all INTERFACE ROBODANCE_HAVE_ROS=1)
endif()
if(TARGET robodance_render)
  target_compile_definitions(robodance_all INTERFACE ROBODANCE_HAVE_MUJOCO=1)
endif()
set(ROBODANCE_LAYERS ${ROBODANCE_LAYERS} PARENT_SCOPE)

file(GLOB ROBODANCE_CLI_SOURCES CONFIGURE_DEPENDS cli/*.cpp)
add_executable(robodance ${ROBODANCE_CLI_SOURCES})
target_link_libraries(robodance PRIVATE robodance_all CLI11::CLI11 nlohmann_json::nlohmann_json robodance_warnings)
set_target_properties(robodance PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
