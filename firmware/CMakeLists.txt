# ftsmc::law - the HAL-free control law: math, model, reference, law. It
# knows nothing of CAN or of a board; tests, the simulators and the MCU image
# link it.
add_library(ftsmc_law STATIC
  src/math.cpp
  src/model.cpp
  src/reference.cpp
  src/law.cpp
  src/quantize.cpp)
add_library(ftsmc::law ALIAS ftsmc_law)
target_include_directories(ftsmc_law PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ftsmc_law PRIVATE ftsmc::firmware_flags)
target_compile_features(ftsmc_law PUBLIC cxx_std_17)

# ftsmc::baselines - the laws the study compares the paper's law against
# (computed-torque PD, boundary-layer SMC, NTSMC alone; docs/study.md).
# Same rules and flags as the law; a separate archive so that the law's
# flash figure (docs/mcu.md, toolchain/budgets.txt) does not include them.
add_library(ftsmc_baselines STATIC src/baselines.cpp)
add_library(ftsmc::baselines ALIAS ftsmc_baselines)
target_link_libraries(ftsmc_baselines PUBLIC ftsmc::law PRIVATE ftsmc::firmware_flags)
target_compile_features(ftsmc_baselines PUBLIC cxx_std_17)

# ftsmc::firmware - the law plus the drive protocol and the control task:
# everything that goes onto the MCU. It reaches hardware only through hal/.
include(${CMAKE_CURRENT_SOURCE_DIR}/firmware.cmake)
