# The robot and vehicle links of the live runtime and their emulators (docs/live.md).
add_library(cms_live_links
  ${CMAKE_CURRENT_LIST_DIR}/rsi_protocol.cc
  ${CMAKE_CURRENT_LIST_DIR}/vehicle_protocol.cc
  ${CMAKE_CURRENT_LIST_DIR}/udp_socket.cc
  ${CMAKE_CURRENT_LIST_DIR}/periodic_clock.cc)
target_link_libraries(cms_live_links PUBLIC cms_core cms_options pugixml::pugixml)

# The robot side (RSI client and clock, simulated plant) and the vehicle side, for tests without hardware.
if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/cms_robot_sim_main.cc)
  add_executable(cms_robot_sim ${CMAKE_CURRENT_LIST_DIR}/cms_robot_sim_main.cc)
  target_link_libraries(cms_robot_sim PRIVATE cms_live_links cms_online_components cms_io cms_cli gflags)
endif()
if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/cms_vehicle_sim_main.cc)
  add_executable(cms_vehicle_sim ${CMAKE_CURRENT_LIST_DIR}/cms_vehicle_sim_main.cc)
  target_link_libraries(cms_vehicle_sim PRIVATE cms_live_links cms_io cms_cli gflags)
endif()
cms_install_libraries(cms_live_links)
cms_install_programs(cms_robot_sim cms_vehicle_sim)
