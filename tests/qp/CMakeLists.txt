# Tests of the structured QP solver (online/qp). Ipopt solves the reference problems.

# Allocation guard for real-time tests (tests/common/allocation_counter.h); other areas link it too.
if(NOT TARGET cms_test_alloc)
  add_library(cms_test_alloc STATIC ${CMAKE_CURRENT_SOURCE_DIR}/../common/allocation_counter.cc)
  target_link_libraries(cms_test_alloc PUBLIC cms_options)
endif()

add_library(cms_qp_ipopt_reference STATIC ipopt_reference.cc)
target_link_libraries(cms_qp_ipopt_reference PUBLIC cms_options cms_qp PkgConfig::IPOPT)

# The solver at the tests' small sizes, compiled once, one size a translation unit (each takes up to
# a minute and 1 GB; two in one exceed 1.5 GB): the sizes declared extern in test_solvers.h.
set(test_solver_sources)
foreach(size 1x1 2x1 3x2 4x2 5x3 6x3)
  string(REPLACE "x" ", " nx_nu ${size})
  set(source ${CMAKE_CURRENT_BINARY_DIR}/test_solver_${size}.cc)
  file(CONFIGURE OUTPUT ${source} CONTENT
       "#include \"tests/qp/test_solvers.h\"\nnamespace cms::qp {\ntemplate class RiccatiIpmSolver<${nx_nu}>;\n}\n")
  list(APPEND test_solver_sources ${source})
endforeach()
add_library(cms_qp_test_solvers STATIC ${test_solver_sources})
target_link_libraries(cms_qp_test_solvers PUBLIC cms_options cms_qp)

cms_add_test(cms_qp_solver_test riccati_ipm_solver_test.cc riccati_ipm_solver_standard_test.cc LIBS cms_qp cms_qp_test_solvers cms_qp_ipopt_reference)
cms_add_test(cms_qp_random_test random_qp_ipopt_test.cc LIBS cms_qp cms_qp_test_solvers cms_qp_ipopt_reference)
cms_add_test(cms_qp_allocation_test allocation_test.cc LIBS cms_qp cms_test_alloc)
if(TARGET cms_qp_hdf5)
  cms_add_test(cms_qp_hdf5_test qp_hdf5_test.cc LIBS cms_qp_hdf5 cms_qp_test_solvers)
  add_dependencies(cms_qp_hdf5_test cms_qp_bench)  # BenchDumpWritesTheStandardProblems runs it.
endif()
