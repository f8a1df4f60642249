# GoogleTest suites, one folder an area; each folder's CMakeLists.txt adds its tests with
# cms_add_test(name sources... LIBS libs...).
include(GoogleTest)
function(cms_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE cms_options GTest::gtest GTest::gtest_main ${ARG_LIBS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       # One variable only: a ';' list is split on its way through gtest_discover_tests.
                       PROPERTIES ENVIRONMENT "CMS_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
                       DISCOVERY_TIMEOUT 60)
endfunction()

# Allocation guard for the real-time tests (tests/common/allocation_counter.h).
add_library(cms_test_alloc STATIC ${CMAKE_CURRENT_SOURCE_DIR}/common/allocation_counter.cc)
target_link_libraries(cms_test_alloc PUBLIC cms_options)

foreach(area core io qp offline online live report identify install cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
