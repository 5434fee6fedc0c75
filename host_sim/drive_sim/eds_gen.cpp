// ftsmc-eds-gen [FILE]: writes the drive's EDS (generated from
// object_dictionary.hpp) to FILE, or to stdout.
#include <cstdio>

#include "eds.hpp"

int main(int argc, char** argv) {
  const std::string text = ftsmc::drive::generate_eds();
  if (argc > 2) {
    std::fprintf(stderr, "usage: ftsmc-eds-gen [FILE]\n");
    return 2;
  }
  std::FILE* f = argc == 2 ? std::fopen(argv[1], "wb") : stdout;
  if (f == nullptr) {
    std::perror(argv[1]);
    return 1;
  }
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (f != stdout) std::fclose(f);
  return ok ? 0 : 1;
}
