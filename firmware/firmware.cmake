# Included by firmware/CMakeLists.txt. ftsmc::firmware = the law + the
# CANopen codecs (CiA 301 subset, CiA 402) + the control task. Same sources
# for the host build and the arm-none-eabi image; hardware only via hal/.
add_library(ftsmc_firmware STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/canopen/cia301.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/canopen/cia402.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/canopen/od.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/canopen/pdo_map.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/control_task.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/motion/move.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/motion/waypoints.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/motion/supervisor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/motion/config.cpp)
add_library(ftsmc::firmware ALIAS ftsmc_firmware)
target_include_directories(ftsmc_firmware PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
# ftsmc::hal is defined after firmware/ (top-level add_subdirectory order);
# target_link_libraries resolves names at generate time, so this is fine.
target_link_libraries(ftsmc_firmware PUBLIC ftsmc::law ftsmc::hal PRIVATE ftsmc::firmware_flags)
target_compile_features(ftsmc_firmware PUBLIC cxx_std_17)
