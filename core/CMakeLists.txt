add_library(cms_core
  parameters.cc
  config.cc
  kinematics.cc
  vibration.cc)
target_link_libraries(cms_core PUBLIC cms_options cms_jet)

add_executable(cms_model cms_model_main.cc)
target_link_libraries(cms_model PRIVATE cms_core cms_cli gflags)
cms_install_libraries(cms_core)
cms_install_programs(cms_model)
