# ftsmc::study - Monte Carlo over ftsmc-sim's loop and the gain design
# (docs/study.md); ftsmc-study is its command line.
find_package(Threads REQUIRED)
add_library(ftsmc_study STATIC monte_carlo.cpp gain_design.cpp prediction_error.cpp)
add_library(ftsmc::study ALIAS ftsmc_study)
target_include_directories(ftsmc_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ftsmc_study PUBLIC ftsmc::simcore Threads::Threads)
target_compile_options(ftsmc_study PRIVATE -Wall -Wextra -Werror)

add_executable(ftsmc-study main.cpp)
target_link_libraries(ftsmc-study PRIVATE ftsmc::study)
target_compile_options(ftsmc-study PRIVATE -Wall -Wextra -Werror)
