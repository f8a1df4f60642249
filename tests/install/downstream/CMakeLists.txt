# A project outside the source tree that uses the installed CMake package (docs/install.md): the two
# lines are find_package and target_link_libraries. tests/install/install_test.sh configures it with
# CMAKE_PREFIX_PATH set to a fresh install.
cmake_minimum_required(VERSION 3.18)
project(cms_downstream LANGUAGES CXX)

find_package(CmsMotionCueing CONFIG REQUIRED)
message(STATUS "CmsMotionCueing_DIR=${CmsMotionCueing_DIR}")

add_executable(cms_downstream main.cc)
target_link_libraries(cms_downstream PRIVATE CmsMotionCueing::core CmsMotionCueing::io)

# The other two library targets, and their dependencies, link too.
add_executable(cms_downstream_link_check link_check.cc)
target_link_libraries(cms_downstream_link_check PRIVATE CmsMotionCueing::offline CmsMotionCueing::online)
