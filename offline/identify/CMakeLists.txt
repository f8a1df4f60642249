# Identification of the vibration model from logs (docs/identification.md): the cms_identify library
# (Ceres output-error fit), its command-line tool, and the mismatch experiment of experiments/identify/.
add_library(cms_identify
  identification_log.cc
  vibration_identification.cc)
target_link_libraries(cms_identify PUBLIC cms_core cms_io Ceres::ceres)

add_executable(cms_identify_bin cms_identify_main.cc)
set_target_properties(cms_identify_bin PROPERTIES OUTPUT_NAME cms_identify)
target_link_libraries(cms_identify_bin PRIVATE cms_identify cms_cli gflags)

# Experiment (docs/identification.md): SM, nominal AM and identified AM on plants that differ from Table IV.
if(TARGET cms_online)
  add_executable(cms_identify_mismatch ${PROJECT_SOURCE_DIR}/experiments/identify/identify_mismatch.cc)
  target_link_libraries(cms_identify_mismatch PRIVATE cms_identify cms_online cms_cli gflags)
endif()
cms_install_libraries(cms_identify)
cms_install_programs(cms_identify_bin cms_identify_mismatch)
