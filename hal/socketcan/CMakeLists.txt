# ftsmc::socketcan - the Linux SocketCAN backend of hal/can.hpp (host only).
add_library(ftsmc_socketcan STATIC src/socketcan_port.cpp)
add_library(ftsmc::socketcan ALIAS ftsmc_socketcan)
target_include_directories(ftsmc_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ftsmc_socketcan PUBLIC ftsmc::hal)
target_compile_options(ftsmc_socketcan PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_compile_features(ftsmc_socketcan PUBLIC cxx_std_17)
