# ftsmc::fdcan - register-level driver for the STM32G4 FDCAN (RM0440 ch. 44).
# Built for the host too, so that tests/unit can run it against a register
# block and a message RAM in ordinary memory. Untested on silicon
# (docs/fdcan.md).
add_library(ftsmc_fdcan STATIC src/fdcan.cpp)
add_library(ftsmc::fdcan ALIAS ftsmc_fdcan)
target_include_directories(ftsmc_fdcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ftsmc_fdcan PUBLIC ftsmc::hal PRIVATE ftsmc::firmware_flags)
target_compile_features(ftsmc_fdcan PUBLIC cxx_std_17)
