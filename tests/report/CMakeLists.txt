# Tests of the result tools: scripts/cms_report.py (figures and index page), scripts/braking_check.py,
# scripts/gap_table.py, scripts/preview_start.py, scripts/wrist_way.py and
# cms_table5 (Table V).
cms_add_test(report_tests report_test.cc LIBS cms_core cms_io)
target_compile_definitions(report_tests PRIVATE
                           CMS_REPORT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/cms_report.py"
                           CMS_BRAKING_CHECK_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/braking_check.py"
                           CMS_GAP_TABLE_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/gap_table.py"
                           CMS_PREVIEW_START_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/preview_start.py"
                           CMS_WRIST_WAY_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/wrist_way.py"
                           CMS_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/configs/default.cfg")
if(TARGET cms_table5)
  target_compile_definitions(report_tests PRIVATE CMS_TABLE5_BIN="$<TARGET_FILE:cms_table5>")
  add_dependencies(report_tests cms_table5)
endif()
