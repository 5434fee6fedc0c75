add_library(ftsmc_simcore STATIC closed_loop.cpp cli.cpp script.cpp trajectory.cpp)
add_library(ftsmc::simcore ALIAS ftsmc_simcore)
target_include_directories(ftsmc_simcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ftsmc_simcore PUBLIC ftsmc::plant ftsmc::float_plant ftsmc::firmware ftsmc::baselines)
target_compile_options(ftsmc_simcore PRIVATE -Wall -Wextra -Werror)

add_executable(ftsmc-sim main.cpp)
target_link_libraries(ftsmc-sim PRIVATE ftsmc::simcore)
target_compile_options(ftsmc-sim PRIVATE -Wall -Wextra -Werror)
