# MPI CyberMotion Simulator motion cueing: model core, offline optimizer, online RTI controller.
cmake_minimum_required(VERSION 3.18)
# FindHDF5 needs the C language enabled.
project(cms_motion_cueing VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CMS_NATIVE_ARCH "Compile for the build machine's CPU (-march=native); the binaries are not portable" ON)
option(CMS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CMS_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(gflags REQUIRED)
find_package(pugixml REQUIRED)  # the robot link's RSI XML (online/live/)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
if(CMS_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()
if(CMS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Install rules and the CMake package (docs/install.md): the areas call cms_install_libraries() and
# cms_install_programs().
include(${PROJECT_SOURCE_DIR}/cmake/CmsInstall.cmake)

# Common compile settings for every project target.
add_library(cms_options INTERFACE)
# Warnings, -O3 and -march=native are choices of this build: BUILD_INTERFACE keeps them out of the
# installed CMake package (cmake/CmsInstall.cmake), whose consumers compile with their own flags.
set(cms_build_flags -Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized
    -Wno-uninitialized  # GCC 12 false positives in Eigen's AVX-512 reductions (GCC PR 105593)
    $<$<CONFIG:Release>:-O3>)
target_compile_options(cms_options INTERFACE "$<BUILD_INTERFACE:${cms_build_flags}>")
if(CMS_NATIVE_ARCH)
  target_compile_options(cms_options INTERFACE $<BUILD_INTERFACE:-march=native>)
endif()
target_compile_features(cms_options INTERFACE cxx_std_17)
# A sanitizer build, e.g. -DCMS_SANITIZE=address for the parser fuzzing (docs/live.md).
set(CMS_SANITIZE "" CACHE STRING "Build with a sanitizer: empty (none) or address")
if(CMS_SANITIZE STREQUAL "address")
  target_compile_options(cms_options INTERFACE -fsanitize=address -fno-omit-frame-pointer)
  target_link_options(cms_options INTERFACE -fsanitize=address)
elseif(NOT CMS_SANITIZE STREQUAL "")
  message(FATAL_ERROR "CMS_SANITIZE must be empty or address, got '${CMS_SANITIZE}'")
endif()
target_include_directories(cms_options INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/${PROJECT_NAME}>)
target_link_libraries(cms_options INTERFACE Eigen3::Eigen)
cms_export_eigen_alignment(cms_options)

# ceres::Jet is header-only: take Ceres' include directories without linking libceres.
add_library(cms_jet INTERFACE)
target_include_directories(cms_jet INTERFACE ${CERES_INCLUDE_DIRS})
target_compile_definitions(cms_jet INTERFACE GLOG_NO_ABBREVIATED_SEVERITIES)

# Each area has its own CMakeLists.txt; an area not yet written is skipped.
foreach(area core io online/qp online online/live offline offline/identify experiments)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
cms_install_package()
include(${PROJECT_SOURCE_DIR}/cmake/CmsPackaging.cmake)
if(CMS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
