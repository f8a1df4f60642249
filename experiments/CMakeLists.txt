# Benchmarks (Google Benchmark) and experiment programs; never part of the test run.
if(CMS_BUILD_BENCHMARKS)
  add_executable(cms_core_bench bench/core_bench.cc)
  target_link_libraries(cms_core_bench PRIVATE cms_core benchmark::benchmark)
endif()
