# Interfaces the firmware needs from a board (header-only), and on Linux the
# SocketCAN backend.
add_library(ftsmc_hal INTERFACE)
add_library(ftsmc::hal ALIAS ftsmc_hal)
target_include_directories(ftsmc_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/socketcan/CMakeLists.txt AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(socketcan)
endif()
