# Proves scripts/check_layers.py can fail: a planted tree whose audio layer
# includes the dance layer must make it exit non-zero with the offence's line.
#   cmake -DPYTHON=python3 -DSCRIPT=scripts/check_layers.py -DWORK=DIR -P check_fails.cmake
file(REMOVE_RECURSE ${WORK})
file(WRITE ${WORK}/include/robodance/dance/choreography.hpp "#pragma once\n")
file(WRITE ${WORK}/include/robodance/audio/decoder.hpp "#pragma once\n#include \"robodance/util/atomic_file.hpp\"\n")
file(WRITE ${WORK}/src/audio/bad.cpp "#include \"robodance/audio/decoder.hpp\"\n#include \"robodance/dance/choreography.hpp\"\n")
execute_process(COMMAND ${PYTHON} ${SCRIPT} --root ${WORK} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(expected "src/audio/bad.cpp includes robodance/dance/choreography.hpp: audio may not include dance\n")
if(rc EQUAL 0)
  message(FATAL_ERROR "check_layers.py passed a tree with an upward include:\n${out}${err}")
endif()
if(NOT out STREQUAL expected)
  message(FATAL_ERROR "check_layers.py (exit ${rc}) printed:\n${out}${err}\nexpected exactly:\n${expected}")
endif()
