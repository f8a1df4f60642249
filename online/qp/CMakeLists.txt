# Structured OCP QP solver (Riccati-based interior point) for the online controller; see docs/qp.md.
add_library(cms_qp solver_types.cc)
target_link_libraries(cms_qp PUBLIC cms_options)

# Benchmark of the standard problems (source in experiments/qp/, built here so that the target exists
# without an experiments/CMakeLists.txt).
add_executable(cms_qp_bench ${PROJECT_SOURCE_DIR}/experiments/qp/cms_qp_bench.cc)
target_link_libraries(cms_qp_bench PRIVATE cms_qp cms_options)
