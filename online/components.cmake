# Estimation, simulated plant and comparison for the online controller (docs/estimation_and_plant.md).
add_library(cms_online_components
  ${CMAKE_CURRENT_LIST_DIR}/kalman_filter.cc
  ${CMAKE_CURRENT_LIST_DIR}/plant.cc
  ${CMAKE_CURRENT_LIST_DIR}/stage_cost.cc)
target_link_libraries(cms_online_components PUBLIC cms_core cms_io cms_options)

add_executable(cms_compare ${CMAKE_CURRENT_LIST_DIR}/cms_compare_main.cc)
target_link_libraries(cms_compare PRIVATE cms_online_components cms_cli gflags)
cms_install_libraries(cms_online_components)
cms_install_programs(cms_compare)
