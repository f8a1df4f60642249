# Tests of the RTI controller, its safety filter, the closed loop, the supervisor and the fault tolerance.
# cms_test_alloc (the allocation guard) is defined in tests/CMakeLists.txt.
cms_add_test(online_rti_tests
  safety_filter_test.cc
  rti_controller_test.cc
  stage_grid_test.cc
  closed_loop_test.cc
  two_plans_test.cc
  plan_worker_test.cc
  LIBS cms_online cms_offline_lib cms_test_alloc)
target_compile_definitions(online_rti_tests PRIVATE CMS_ONLINE_BIN="$<TARGET_FILE:cms_online_bin>")
add_dependencies(online_rti_tests cms_online_bin)
# Supervisor, guards, control cycle and fault tolerance (with the cms_online fault flags).
cms_add_test(online_fault_tests
  supervisor_test.cc
  fault_tolerance_test.cc
  LIBS cms_online cms_test_alloc)
target_compile_definitions(online_fault_tests PRIVATE CMS_ONLINE_BIN="$<TARGET_FILE:cms_online_bin>")
add_dependencies(online_fault_tests cms_online_bin)
# The advanced step: tangential predictor, predictor controller, closed loop.
cms_add_test(online_advanced_step_tests
  advanced_step_test.cc
  LIBS cms_online cms_test_alloc)
