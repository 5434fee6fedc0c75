// The EDS (CiA 306) of one ftsmc joint drive, written from the object
// dictionary table (object_dictionary.hpp). Host code.
#pragma once

#include <string>

namespace ftsmc::drive {

// The complete file text, byte for byte what host_sim/drive_sim/ftsmc-drive.eds holds.
std::string generate_eds();

}  // namespace ftsmc::drive
