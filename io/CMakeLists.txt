# cms_io: recordings and trajectories in HDF5/CSV (SPEC 9), IMU import (SPEC 8), synthetic reference
# signals (SPEC 7), and the cms_signal tool.
add_library(cms_io
  atomic_write.cc
  h5_util.cc
)
if(TARGET hdf5::hdf5_cpp)
  target_link_libraries(cms_io PUBLIC cms_options hdf5::hdf5_cpp hdf5::hdf5)
else()
  target_include_directories(cms_io SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
  target_compile_definitions(cms_io PUBLIC ${HDF5_DEFINITIONS})
  target_link_libraries(cms_io PUBLIC cms_options ${HDF5_LIBRARIES})
endif()
