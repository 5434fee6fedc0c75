# ftsmc-drive-sim: two CiA 402 joint drives + the true plant on one CAN
# interface. The drive logic (drive_core) is a library so that the protocol
# unit tests can run it over an in-memory bus.
add_library(ftsmc_drive_core STATIC drive_core.cpp inject.cpp eds.cpp)
add_library(ftsmc::drive_core ALIAS ftsmc_drive_core)
target_include_directories(ftsmc_drive_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ftsmc_drive_core PUBLIC ftsmc::firmware ftsmc::plant)
target_compile_options(ftsmc_drive_core PRIVATE -Wall -Wextra -Werror)

if(TARGET ftsmc::socketcan)
  add_executable(ftsmc-drive-sim main.cpp)
  target_link_libraries(ftsmc-drive-sim PRIVATE ftsmc::drive_core ftsmc::socketcan ftsmc::simcore)
  target_compile_options(ftsmc-drive-sim PRIVATE -Wall -Wextra -Werror)
endif()

# The EDS files and docs/object-dictionary.md are generated from the object
# dictionary tables (object_dictionary.hpp, firmware's task/controller_od.hpp).
# `--target update-eds` rewrites the checked-in files; the unit tests
# DriveEds.*, ControllerEds.* and ObjectDictionaryDocs.* fail when they are stale.
add_executable(ftsmc-eds-gen eds_gen.cpp)
target_link_libraries(ftsmc-eds-gen PRIVATE ftsmc::drive_core)
target_compile_options(ftsmc-eds-gen PRIVATE -Wall -Wextra -Werror)
add_custom_target(update-eds
  COMMAND ftsmc-eds-gen ${CMAKE_CURRENT_SOURCE_DIR}/ftsmc-drive.eds
  COMMAND ftsmc-eds-gen --controller ${PROJECT_SOURCE_DIR}/host_sim/controller/ftsmc-controller.eds
  COMMAND ftsmc-eds-gen --markdown ${PROJECT_SOURCE_DIR}/docs/object-dictionary.md
  DEPENDS ftsmc-eds-gen
  COMMENT "Regenerating ftsmc-drive.eds, ftsmc-controller.eds and docs/object-dictionary.md from the object dictionary tables")
