# Tests of the robot and vehicle links, their fuzzing, and the emulators (docs/live.md).
cms_add_test(live_links_tests
  ${CMAKE_CURRENT_LIST_DIR}/rsi_protocol_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/vehicle_protocol_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/udp_socket_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/periodic_clock_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/links_fuzz_test.cc
  ${CMAKE_CURRENT_LIST_DIR}/robot_sim_test.cc
  LIBS cms_live_links cms_io cms_test_alloc pugixml::pugixml)
add_dependencies(live_links_tests cms_robot_sim cms_vehicle_sim)  # robot_sim_test.cc runs them
