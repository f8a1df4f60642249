cms_add_test(io_tests
  h5_util_test.cc
  recording_io_test.cc
  signal_filter_test.cc
  synthetic_test.cc
  imu_import_test.cc
  cms_signal_cli_test.cc
  LIBS cms_io)
target_compile_definitions(io_tests PRIVATE CMS_SIGNAL_BIN="$<TARGET_FILE:cms_signal>"
                           CMS_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
add_dependencies(io_tests cms_signal)

# Bad files of every reader, at the library level and through the programs (docs/formats.md).
cms_add_test(io_bad_files_test bad_files_test.cc LIBS cms_io cms_core cms_qp_hdf5)
target_compile_definitions(io_bad_files_test PRIVATE CMS_DEFAULT_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(io_bad_files_test cms_signal cms_offline cms_online_bin cms_compare cms_model)

# The vehicle-model reference (io/vehicle_maneuver.h).
cms_add_test(io_vehicle_maneuver_test vehicle_maneuver_test.cc LIBS cms_io)
