# The live runtime's cycle over the links (docs/live.md) and the cms_live program.
add_library(cms_live_runtime
  ${CMAKE_CURRENT_LIST_DIR}/robot_link.cc
  ${CMAKE_CURRENT_LIST_DIR}/reference_source.cc
  ${CMAKE_CURRENT_LIST_DIR}/live_runtime.cc)
target_link_libraries(cms_live_runtime PUBLIC cms_live_links cms_live_log cms_online Threads::Threads)

add_executable(cms_live ${CMAKE_CURRENT_LIST_DIR}/cms_live_main.cc)
target_link_libraries(cms_live PRIVATE cms_live_runtime cms_cli)
cms_install_libraries(cms_live_runtime)
cms_install_programs(cms_live)
