# Online RTI controller (paper Sec. III-D), its estimation, plant simulator and tools; the QP solver
# is in qp/ (added from the top level).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/components.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/components.cmake)  # Kalman filter, plant, stage cost, cms_compare
endif()

add_library(cms_online
  rti_controller.cc
  safety_filter.cc
  measurement_guard.cc
  supervisor.cc
  control_cycle.cc
  plan_worker.cc
  closed_loop.cc
  presets.cc)
find_package(Threads REQUIRED)
target_link_libraries(cms_online PUBLIC cms_core cms_qp cms_qp_hdf5 cms_io cms_online_components Threads::Threads)

add_executable(cms_online_bin cms_online_main.cc)
set_target_properties(cms_online_bin PROPERTIES OUTPUT_NAME cms_online)
target_link_libraries(cms_online_bin PRIVATE cms_online cms_cli gflags)
cms_install_libraries(cms_online)
cms_install_programs(cms_online_bin)
