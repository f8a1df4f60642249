# Benchmarks (Google Benchmark) and experiment programs; never part of the test run.
if(CMS_BUILD_BENCHMARKS)
  add_executable(cms_core_bench bench/core_bench.cc)
  target_link_libraries(cms_core_bench PRIVATE cms_core cms_cli benchmark::benchmark)
endif()
if(CMS_BUILD_BENCHMARKS AND TARGET cms_live_log)
  add_executable(cms_live_log_bench bench/live_log_bench.cc)
  target_link_libraries(cms_live_log_bench PRIVATE cms_live_log cms_cli benchmark::benchmark)
endif()

# The paper's Table V in simulation (writes docs/results.md; see experiments/reproduce_table5.sh).
if(TARGET cms_online)
  add_executable(cms_table5 table5/table5.cc)
  target_link_libraries(cms_table5 PRIVATE cms_online cms_cli gflags)
endif()

# The RTI controller's QP warm start compared on a recording (docs/online.md, "QP warm start").
if(TARGET cms_online AND TARGET cms_cli)
  add_executable(cms_warm_start_study online/warm_start_study.cc)
  target_link_libraries(cms_warm_start_study PRIVATE cms_online cms_cli)
endif()

# The online controller's gap to the best achievable motion (docs/results.md; experiments/gap_study.sh).
if(TARGET cms_online AND TARGET cms_cli)
  add_executable(cms_gap_study online/gap_study.cc)
  target_link_libraries(cms_gap_study PRIVATE cms_online cms_offline_online_start cms_cli)
endif()
cms_install_programs(cms_core_bench cms_live_log_bench cms_table5 cms_warm_start_study cms_gap_study)
