# The install, the CMake package and the example configs (docs/install.md).

# configs/: every file loads through the programs' own config readers and gives their defaults.
if(TARGET cms_live_runtime)
  cms_add_test(configs_test configs_test.cc LIBS cms_core cms_online cms_live_runtime)
  target_compile_definitions(configs_test PRIVATE CMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# cmake --install into a temporary prefix, a downstream project against it, the installed programs.
add_test(NAME install.downstream
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_CXX_COMPILER} ${CMAKE_C_COMPILER})
# The downstream build takes both cores of a small machine.
set_tests_properties(install.downstream PROPERTIES TIMEOUT 300 PROCESSORS 2)
