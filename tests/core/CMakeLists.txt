cms_add_test(core_tests
  kinematics_test.cc
  axis_dynamics_test.cc
  vibration_test.cc
  config_test.cc
  cms_model_cli_test.cc
  LIBS cms_core)
target_compile_definitions(core_tests PRIVATE CMS_MODEL_BIN="$<TARGET_FILE:cms_model>")
add_dependencies(core_tests cms_model)
