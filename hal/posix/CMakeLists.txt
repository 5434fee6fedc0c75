# ftsmc::posix_storage - the host's file backend of hal/storage.hpp (host only).
add_library(ftsmc_posix_storage STATIC src/file_slots.cpp)
add_library(ftsmc::posix_storage ALIAS ftsmc_posix_storage)
target_include_directories(ftsmc_posix_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ftsmc_posix_storage PUBLIC ftsmc::hal)
target_compile_options(ftsmc_posix_storage PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_compile_features(ftsmc_posix_storage PUBLIC cxx_std_17)
