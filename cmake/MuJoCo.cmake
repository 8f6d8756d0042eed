# MuJoCo (Debian 12: libmujoco-dev 2.2.2) and a headless OpenGL for its
# renderer (EGL or OSMesa, opened at run time), both optional. Defines:
#   ROBODANCE_HAVE_MUJOCO  - the physics backend can be built (target robodance::mujoco)
#   ROBODANCE_HAVE_VIDEO   - the video renderer can be built (ROBODANCE_GL_INCLUDE_DIRS)
#
# Debian's mujocoConfig.cmake defines mujoco::mujoco but lists
# /usr/include/libqhull_r/ (from libqhull-dev, not a dependency) in its include
# directories, and CMake refuses a missing include directory of an imported
# target; MuJoCo's public headers never include qhull. So the imported target
# is used only with that directory dropped, or made from the header and library.
find_package(mujoco 2.2 CONFIG QUIET)
if(TARGET mujoco::mujoco)
  get_target_property(_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_mj_kept "")
  foreach(dir IN LISTS _mj_inc)
    if(EXISTS "${dir}")
      list(APPEND _mj_kept "${dir}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mj_kept}")
  add_library(robodance::mujoco INTERFACE IMPORTED)
  target_link_libraries(robodance::mujoco INTERFACE mujoco::mujoco)
else()
  find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
  find_library(MUJOCO_LIBRARY mujoco)
  if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY)
    add_library(robodance::mujoco UNKNOWN IMPORTED)
    set_target_properties(robodance::mujoco PROPERTIES IMPORTED_LOCATION "${MUJOCO_LIBRARY}"
                                                       INTERFACE_INCLUDE_DIRECTORIES "${MUJOCO_INCLUDE_DIR}")
  endif()
endif()
if(TARGET robodance::mujoco)
  set(ROBODANCE_HAVE_MUJOCO ON)
  message(STATUS "MuJoCo found: building the mujoco backend")
else()
  set(ROBODANCE_HAVE_MUJOCO OFF)
  message(STATUS "MuJoCo not found (apt install libmujoco-dev): no mujoco backend, no video")
endif()

# The renderer opens libEGL or libOSMesa at run time (src/render/gl_context.hpp
# says why neither is linked): the build needs their headers only.
find_path(ROBODANCE_EGL_INCLUDE EGL/egl.h)
find_path(ROBODANCE_OSMESA_INCLUDE GL/osmesa.h)
if(ROBODANCE_HAVE_MUJOCO AND ROBODANCE_EGL_INCLUDE AND ROBODANCE_OSMESA_INCLUDE)
  set(ROBODANCE_HAVE_VIDEO ON)
  set(ROBODANCE_GL_INCLUDE_DIRS ${ROBODANCE_EGL_INCLUDE} ${ROBODANCE_OSMESA_INCLUDE})
else()
  set(ROBODANCE_HAVE_VIDEO OFF)
  if(ROBODANCE_HAVE_MUJOCO)
    message(STATUS "EGL or OSMesa headers not found (apt install libegl-dev libosmesa6-dev): no video")
  endif()
endif()
