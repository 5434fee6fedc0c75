find_package(GTest REQUIRED)
include(GoogleTest)

foreach(suite unit protocol hil mcu fault fuzz bench client)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()
