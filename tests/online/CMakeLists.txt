# Online tests: estimation, plant and comparison (components.cmake), RTI controller and closed loop
# (rti.cmake).
foreach(part components rti)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
  endif()
endforeach()
