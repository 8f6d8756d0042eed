# Makes the core library usable from another CMake project:
#   find_package(robodance) ; target_link_libraries(app robodance::robodance)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS robodance_core ${ROBODANCE_CORE_LAYERS} robodance_warnings EXPORT robodanceTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS robodance RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Baxter's meshes (found at run time by robot::baxter_mesh_dir()).
install(DIRECTORY data/baxter_meshes DESTINATION ${CMAKE_INSTALL_DATADIR}/robodance)
# The headers of the installed layers only (each its own folder) and the
# top-level ones they all share: the optional backends (MuJoCo, ROS, video)
# are not installed, so neither are their headers.
file(GLOB ROBODANCE_SHARED_HEADERS include/robodance/*.hpp)
install(FILES ${ROBODANCE_SHARED_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/robodance)
foreach(layer ${ROBODANCE_CORE_LAYERS})
  string(REGEX REPLACE "^robodance_" "" dir ${layer})
  if(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/include/robodance/${dir})
    install(DIRECTORY include/robodance/${dir} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/robodance)
  endif()
endforeach()
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/robodance/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/robodance)
install(EXPORT robodanceTargets NAMESPACE robodance:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/robodance)
configure_package_config_file(cmake/robodanceConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/robodanceConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/robodance)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/robodanceConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/robodanceConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/robodanceConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/robodance)
