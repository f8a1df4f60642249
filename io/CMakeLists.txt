# cms_io: recordings and trajectories in HDF5/CSV, IMU import, synthetic reference signals
# (docs/formats.md), and the cms_signal tool.
add_library(cms_io
  atomic_write.cc
  csv.cc
  data_paths.cc
  h5_util.cc
  imu_import.cc
  recording.cc
  signal_filter.cc
  synthetic.cc
  trajectory.cc
  vehicle_maneuver.cc
)
if(TARGET hdf5::hdf5_cpp)
  target_link_libraries(cms_io PUBLIC cms_options hdf5::hdf5_cpp hdf5::hdf5)
else()
  target_include_directories(cms_io SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
  target_compile_definitions(cms_io PUBLIC ${HDF5_DEFINITIONS})
  target_link_libraries(cms_io PUBLIC cms_options ${HDF5_LIBRARIES})
endif()
# The bundled data (data/), so tools can default to the shipped real recording: the installed copy
# next to the program (its path from bin/, cmake/CmsInstall.cmake), else the source tree's
# (io/data_paths.h).
target_compile_definitions(cms_io PRIVATE CMS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
set_source_files_properties(data_paths.cc PROPERTIES COMPILE_DEFINITIONS
                            CMS_DATA_DIR_FROM_BINDIR="${CMS_DATA_DIR_FROM_BINDIR}")

# The command-line contract shared by the programs (docs/cli.md).
add_library(cms_cli cli.cc cli_progress.cc)
target_link_libraries(cms_cli PUBLIC cms_options gflags)
# --version prints the project's version; --help lists the flags defined in the project's sources.
target_compile_definitions(cms_cli PRIVATE CMS_VERSION="${PROJECT_VERSION}" CMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(cms_signal cms_signal.cc)
target_link_libraries(cms_signal PRIVATE cms_io cms_cli gflags)
cms_install_libraries(cms_io cms_cli)
cms_install_programs(cms_signal)
