# cms_offline_lib: the offline optimizer -- the optimal control problem of paper eq. (11)-(13)
# over a whole recording, solved by Ipopt with MUMPS; cms_offline: its command-line tool.
add_library(cms_offline_lib
  offline_problem.cc
  offline_solver.cc
  offline_trajectory.cc
  output_hessian.cc)
target_link_libraries(cms_offline_lib PUBLIC cms_core cms_io PkgConfig::IPOPT)

# The second start from the online controller's run (offline/online_start.h): needs the closed loop.
add_library(cms_offline_online_start online_start.cc)
target_link_libraries(cms_offline_online_start PUBLIC cms_offline_lib cms_online)

add_executable(cms_offline cms_offline_main.cc)
target_link_libraries(cms_offline PRIVATE cms_offline_online_start cms_cli gflags)

# Experiment helper (experiments/bench_offline.sh): the bundled recording repeated to a given length.
add_executable(make_long_reference ${PROJECT_SOURCE_DIR}/experiments/offline/make_long_reference.cc)
target_link_libraries(make_long_reference PRIVATE cms_io cms_cli gflags)

# Experiment (docs/offline.md): where along the recording the dual infeasibility lives.
add_executable(offline_dual_profile ${PROJECT_SOURCE_DIR}/experiments/offline/offline_dual_profile.cc)
target_link_libraries(offline_dual_profile PRIVATE cms_offline_lib cms_cli gflags)
cms_install_libraries(cms_offline_lib cms_offline_online_start)
# make_long_reference and offline_dual_profile are helpers of experiments/bench_offline.sh and
# docs/offline.md, run from the build tree: not installed.
cms_install_programs(cms_offline)
