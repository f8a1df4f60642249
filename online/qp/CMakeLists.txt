# Structured OCP QP solver (Riccati-based interior point) for the online controller; see docs/qp.md.
# cms_qp is what the controller links: Eigen only, no HDF5.
add_library(cms_qp solver_types.cc riccati_ipm_solver_16x8.cc riccati_ipm_solver_22x8.cc standard_problems.cc)
target_link_libraries(cms_qp PUBLIC cms_options)

# HDF5 export/import of QPs (replay of failed online QPs), on io/h5_util.h.
if(TARGET cms_io)
  add_library(cms_qp_hdf5 qp_hdf5.cc)
  target_link_libraries(cms_qp_hdf5 PUBLIC cms_qp cms_io)
endif()

# Benchmark of the standard problems (source in experiments/qp/, built here so that the target exists
# without an experiments/CMakeLists.txt).
add_executable(cms_qp_bench ${CMAKE_CURRENT_SOURCE_DIR}/../../experiments/qp/cms_qp_bench.cc)
target_link_libraries(cms_qp_bench PRIVATE cms_qp cms_options cms_cli gflags)
if(TARGET cms_qp_hdf5)
  target_link_libraries(cms_qp_bench PRIVATE cms_qp_hdf5)
  target_compile_definitions(cms_qp_bench PRIVATE CMS_QP_HAVE_HDF5)
endif()
cms_install_libraries(cms_qp)
if(TARGET cms_qp_hdf5)
  cms_install_libraries(cms_qp_hdf5)
endif()
cms_install_programs(cms_qp_bench)
