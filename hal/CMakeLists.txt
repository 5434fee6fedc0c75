# Interfaces the firmware needs from a board (header-only), the STM32G4
# FDCAN driver (host and cross), and on Linux the SocketCAN backend and the
# file backend of the record store.
add_library(ftsmc_hal INTERFACE)
add_library(ftsmc::hal ALIAS ftsmc_hal)
target_include_directories(ftsmc_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_subdirectory(stm32g4)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/socketcan/CMakeLists.txt AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(socketcan)
endif()
if(NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(posix)
endif()
