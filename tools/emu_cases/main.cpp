// emu-cases-host: the emulator image's scenarios on the host, printing the lines the image prints (without its
// measurement lines). usage: emu-cases-host [--numeric float|fixed]   (the image's default numeric; float)
#include <cstdio>
#include <cstring>

#include "sim_hal/emu_cases.hpp"

int main(int argc, char** argv) {
  bool fixed = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--numeric") == 0 && i + 1 < argc) {
      const char* v = argv[++i];
      if (std::strcmp(v, "fixed") != 0 && std::strcmp(v, "float") != 0) {
        std::fprintf(stderr, "emu-cases-host: --numeric must be float or fixed\n");
        return 2;
      }
      fixed = std::strcmp(v, "fixed") == 0;
    } else {
      std::fprintf(stderr, "usage: emu-cases-host [--numeric float|fixed]\n");
      return 2;
    }
  }
  static sim_hal::emu::Runner run;  // static: the same storage class as in the image
  int refused = 0;
  for (std::size_t i = 0; i < sim_hal::emu::case_count(); ++i) {
    if (!run.start(sim_hal::emu::case_at(i), fixed)) ++refused;
    do {
      run.tick();
    } while (run.after_tick());
    std::fputs(run.summary().c_str(), stdout);
  }
  return refused == 0 ? 0 : 1;
}
