# CPack: `cpack -G DEB` in the build folder builds the tree (CPack's preinstall step) and packs the
# install (cmake/CmsInstall.cmake) into a .deb that installs under /usr (docs/install.md).
# dpkg-shlibdeps computes the runtime dependencies of the programs (the shared libraries of Ipopt,
# HDF5, gflags, pugixml, Ceres, ...); the -dev packages that the CMake package's consumers compile
# against are recommended. With CMS_NATIVE_ARCH (the default) the programs are compiled for this
# machine's CPU: configure with -DCMS_NATIVE_ARCH=OFF for a package that runs on any x86-64.
include_guard(GLOBAL)

set(CPACK_PACKAGE_NAME cms-motion-cueing)  # Debian package names have no underscores
set(CPACK_PACKAGE_VENDOR "cms_motion_cueing")
set(CPACK_PACKAGE_CONTACT "cms_motion_cueing maintainers <cms-motion-cueing@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Model-predictive motion cueing for the MPI CyberMotion Simulator: programs, libraries, data")
set(CPACK_PACKAGE_DESCRIPTION
    "Kinematics and inertial outputs of the 8-axis CyberMotion Simulator, the offline optimum with Ipopt, the real-time iteration controller with its own Riccati QP solver, the live runtime over RSI, the bundled recording, example configs and the CMake package CmsMotionCueing.")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_SOURCE_GENERATOR "")

set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The CMake package's find_dependency() calls, and the figures of cms_report.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS
    "cmake, pkg-config, g++, libeigen3-dev, libceres-dev, coinor-libipopt-dev, libhdf5-dev, libgflags-dev, libpugixml-dev, python3-numpy, python3-h5py, python3-matplotlib")

include(CPack)
