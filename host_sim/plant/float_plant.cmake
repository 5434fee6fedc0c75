# ftsmc::float_plant - the float two-link plant (float_plant.hpp): portable,
# built for the host (ftsmc-sim --plant float, host builds of the MCU images)
# and for the target (the MCU images). Included by host_sim/CMakeLists.txt
# and toolchain/CMakeLists.txt.
add_library(ftsmc_float_plant STATIC ${CMAKE_CURRENT_LIST_DIR}/float_plant.cpp)
add_library(ftsmc::float_plant ALIAS ftsmc_float_plant)
target_include_directories(ftsmc_float_plant PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(ftsmc_float_plant PUBLIC ftsmc::law PRIVATE ftsmc::firmware_flags)
if(NOT CMAKE_CROSSCOMPILING)
  # Same rounding on the host as on the target (the MCU presets use it too).
  target_compile_options(ftsmc_float_plant PRIVATE -ffp-contract=off)
endif()
