cms_add_test(offline_tests
  offline_problem_test.cc
  offline_solver_test.cc
  cms_offline_cli_test.cc
  long_reference_test.cc
  online_start_test.cc
  LIBS cms_offline_lib cms_offline_online_start)
target_compile_definitions(offline_tests PRIVATE CMS_OFFLINE_BIN="$<TARGET_FILE:cms_offline>")
add_dependencies(offline_tests cms_offline)
