# ftsmc-controller: the firmware control task (the same firmware/ sources as
# the MCU image) built for Linux with the SocketCAN HAL.
if(TARGET ftsmc::socketcan)
  add_executable(ftsmc-controller main.cpp)
  target_link_libraries(ftsmc-controller PRIVATE ftsmc::firmware ftsmc::socketcan ftsmc::posix_storage ftsmc::simcore)
  target_compile_options(ftsmc-controller PRIVATE -Wall -Wextra -Werror)
endif()
