// ftsmc-eds-gen [--controller | --markdown] [FILE]: writes the drive's EDS
// (generated from object_dictionary.hpp), with --controller the
// controller's (ftsmc/task/controller_od.hpp), with --markdown the docs'
// object tables of both (docs/object-dictionary.md), to FILE or to stdout.
#include <cstdio>
#include <cstring>

#include "eds.hpp"

int main(int argc, char** argv) {
  int a = 1;
  bool controller = false, markdown = false;
  if (a < argc && std::strcmp(argv[a], "--controller") == 0) {
    controller = true;
    ++a;
  } else if (a < argc && std::strcmp(argv[a], "--markdown") == 0) {
    markdown = true;
    ++a;
  }
  if (argc - a > 1) {
    std::fprintf(stderr, "usage: ftsmc-eds-gen [--controller | --markdown] [FILE]\n");
    return 2;
  }
  const std::string text =
      markdown ? ftsmc::drive::generate_object_tables()
               : ftsmc::drive::generate_eds(controller ? ftsmc::drive::controller_eds_device()
                                                       : ftsmc::drive::drive_eds_device());
  std::FILE* f = a < argc ? std::fopen(argv[a], "wb") : stdout;
  if (f == nullptr) {
    std::perror(argv[a]);
    return 1;
  }
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (f != stdout) std::fclose(f);
  return ok ? 0 : 1;
}
