# The live runtime's logger (docs/live.md, "The logger"): the lock-free ring (spsc_ring.h, header only)
# and the writer thread that appends every cycle's record to an HDF5 Trajectory file.
find_package(Threads REQUIRED)
add_library(cms_live_log ${CMAKE_CURRENT_LIST_DIR}/live_log.cc)
target_link_libraries(cms_live_log PUBLIC cms_io cms_core cms_online_components Threads::Threads)
cms_install_libraries(cms_live_log)
