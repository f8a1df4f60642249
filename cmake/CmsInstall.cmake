# Install rules and the CMake package CmsMotionCueing (docs/install.md).
#
# The areas call cms_install_libraries() and cms_install_programs() next to their add_library() and
# add_executable(); the top level calls cms_install_package() once every area is added. A downstream
# project then needs two lines:
#
#   find_package(CmsMotionCueing CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE CmsMotionCueing::online)
include_guard(GLOBAL)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CMS_PACKAGE_NAME CmsMotionCueing)
# Headers keep the source layout (core/..., io/..., offline/..., online/...) under one folder of
# their own, so that a system install does not put folders named core/ or io/ into /usr/include.
set(CMS_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/${PROJECT_NAME})
set(CMS_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/${CMS_PACKAGE_NAME})
# Bundled data and example configs: share/cms_motion_cueing/{data,configs}.
set(CMS_INSTALL_SHAREDIR ${CMAKE_INSTALL_DATADIR}/${PROJECT_NAME})
set(CMS_INSTALL_DATADIR ${CMS_INSTALL_SHAREDIR}/data)
set(CMS_INSTALL_CONFIGDIR ${CMS_INSTALL_SHAREDIR}/configs)
# io/data_paths.cc looks for the installed data here, relative to the running program's folder.
file(RELATIVE_PATH CMS_DATA_DIR_FROM_BINDIR ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/${PROJECT_NAME}/data)

# Libraries: installed, exported as CmsMotionCueing::<name>, where <name> is the target's name
# without its cms_ prefix (and without _lib: cms_offline_lib is CmsMotionCueing::offline).
function(cms_install_libraries)
  foreach(target IN LISTS ARGN)
    string(REGEX REPLACE "^cms_" "" export_name ${target})
    string(REGEX REPLACE "_lib$" "" export_name ${export_name})
    set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
    install(TARGETS ${target} EXPORT ${CMS_PACKAGE_NAME}Targets
            ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
            LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
            RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endforeach()
endfunction()

# Programs a user runs (not tests): installed into bin/. Targets that do not exist in this
# configuration (e.g. benchmarks with CMS_BUILD_BENCHMARKS=OFF) are skipped.
function(cms_install_programs)
  foreach(target IN LISTS ARGN)
    if(TARGET ${target})
      install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    endif()
  endforeach()
endfunction()

function(cms_install_package)
  # The compile settings every target shares, and Ceres' header-only jets.
  cms_install_libraries(cms_options cms_jet)

  # Public headers, in their source layout.
  foreach(area core io offline online)
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/${area} DESTINATION ${CMS_INSTALL_INCLUDEDIR}
            FILES_MATCHING PATTERN "*.h")
  endforeach()

  # Bundled data and example configs.
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMS_INSTALL_DATADIR})
  if(EXISTS ${PROJECT_SOURCE_DIR}/configs)
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${CMS_INSTALL_CONFIGDIR})
  endif()
  # The figures of any of the project's HDF5 files (python3 with numpy, h5py, matplotlib).
  install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/cms_report.py DESTINATION ${CMAKE_INSTALL_BINDIR}
          RENAME cms_report)

  install(EXPORT ${CMS_PACKAGE_NAME}Targets NAMESPACE ${CMS_PACKAGE_NAME}::
          DESTINATION ${CMS_INSTALL_CMAKEDIR})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/${CMS_PACKAGE_NAME}Config.cmake.in
                                ${PROJECT_BINARY_DIR}/${CMS_PACKAGE_NAME}Config.cmake
                                INSTALL_DESTINATION ${CMS_INSTALL_CMAKEDIR}
                                PATH_VARS CMS_INSTALL_INCLUDEDIR CMS_INSTALL_DATADIR
                                          CMS_INSTALL_CONFIGDIR)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/${CMS_PACKAGE_NAME}ConfigVersion.cmake
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/${CMS_PACKAGE_NAME}Config.cmake
                ${PROJECT_BINARY_DIR}/${CMS_PACKAGE_NAME}ConfigVersion.cmake
          DESTINATION ${CMS_INSTALL_CMAKEDIR})
endfunction()

# Eigen's fixed-size types are aligned to EIGEN_MAX_STATIC_ALIGN_BYTES, which follows the SIMD flags
# (32 bytes with AVX, 16 without): a consumer compiled without this build's -march=native would lay
# out Vec4, Mat3 and every struct holding them differently from the installed libraries. The exported
# interface therefore fixes both of Eigen's alignment bounds to what this build uses (Eigen's
# documented way to keep code with different SIMD options binary compatible); the build itself is
# unchanged. `target` is the interface target every library links (cms_options).
function(cms_export_eigen_alignment target)
  set(flags "")
  if(CMS_NATIVE_ARCH)
    set(flags -march=native)
  endif()
  if(NOT DEFINED CMS_EIGEN_ALIGN_FLAGS OR NOT CMS_EIGEN_ALIGN_FLAGS STREQUAL "${flags}")
    set(source ${PROJECT_BINARY_DIR}/CMakeFiles/cms_eigen_alignment.cc)
    file(WRITE ${source} "#include <Eigen/Core>\n#include <cstdio>\n"
         "int main() { std::printf(\"%d;%d\", EIGEN_MAX_STATIC_ALIGN_BYTES, EIGEN_MAX_ALIGN_BYTES); }\n")
    try_run(run_result compile_result ${PROJECT_BINARY_DIR}/CMakeFiles/cms_eigen_alignment ${source}
            COMPILE_DEFINITIONS ${flags}
            LINK_LIBRARIES Eigen3::Eigen
            COMPILE_OUTPUT_VARIABLE compile_output
            RUN_OUTPUT_VARIABLE run_output)
    if(NOT compile_result OR NOT run_result EQUAL 0)
      message(FATAL_ERROR "cannot determine Eigen's alignment for '${flags}': ${compile_output}")
    endif()
    set(CMS_EIGEN_ALIGN_FLAGS "${flags}" CACHE INTERNAL "flags of CMS_EIGEN_ALIGN_BYTES")
    set(CMS_EIGEN_ALIGN_BYTES "${run_output}" CACHE INTERNAL "Eigen's static and maximal alignment")
  endif()
  list(GET CMS_EIGEN_ALIGN_BYTES 0 static_bytes)
  list(GET CMS_EIGEN_ALIGN_BYTES 1 max_bytes)
  target_compile_definitions(${target} INTERFACE
                             $<INSTALL_INTERFACE:EIGEN_MAX_STATIC_ALIGN_BYTES=${static_bytes}>
                             $<INSTALL_INTERFACE:EIGEN_MAX_ALIGN_BYTES=${max_bytes}>)
endfunction()
