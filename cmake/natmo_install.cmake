# The installed package: `cmake --install build --prefix P` puts the natmo
# command, the libraries (natmo::ir, model, runtime, planning, compiler), their
# headers, the built-in robots, natmoConfig.cmake and natmo.pc under P, so that
# another project finds natmo with find_package(natmo) or pkg-config.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(NATMO_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/natmo)

# natmo_install_library(TARGET NAME): installs TARGET (exported as natmo::NAME)
# and the headers under its include/. The libraries are static and built as
# position-independent code, so that they can go into a user's shared
# object as well (a simulator plugin, the Python module).
function(natmo_install_library target name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name}
                        POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS ${target} EXPORT natmoTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# After every library is defined (the top CMakeLists.txt calls it last).
function(natmo_install_package)
  install(TARGETS natmo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # The robots are embedded in natmo::model; the files are for users who
  # want to read or adapt them.
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/robots/
          DESTINATION ${CMAKE_INSTALL_DATADIR}/natmo/robots)
  install(EXPORT natmoTargets NAMESPACE natmo::
          DESTINATION ${NATMO_INSTALL_CMAKEDIR})
  configure_package_config_file(
    ${PROJECT_SOURCE_DIR}/cmake/natmoConfig.cmake.in
    ${PROJECT_BINARY_DIR}/natmoConfig.cmake
    INSTALL_DESTINATION ${NATMO_INSTALL_CMAKEDIR})
  write_basic_package_version_file(
    ${PROJECT_BINARY_DIR}/natmoConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/natmoConfig.cmake
                ${PROJECT_BINARY_DIR}/natmoConfigVersion.cmake
          DESTINATION ${NATMO_INSTALL_CMAKEDIR})
  # pkg-config: every natmo library, dependencies first-needed last, and
  # Eigen's alignment (cmake/natmo_arch.cmake).
  list(TRANSFORM NATMO_EIGEN_ABI_DEFINITIONS PREPEND "-D"
       OUTPUT_VARIABLE NATMO_PC_CFLAGS)
  string(JOIN " " NATMO_PC_CFLAGS ${NATMO_PC_CFLAGS})
  # The prefix relative to the .pc file, so that it is chosen at install time.
  file(RELATIVE_PATH NATMO_PC_PREFIX
       /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
  string(REGEX REPLACE "/$" "" NATMO_PC_PREFIX "${NATMO_PC_PREFIX}")
  configure_file(${PROJECT_SOURCE_DIR}/cmake/natmo.pc.in
                 ${PROJECT_BINARY_DIR}/natmo.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/natmo.pc
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endfunction()
