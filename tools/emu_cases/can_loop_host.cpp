// can-loop-host: the CAN-path emulator image's cases (tools/axis_image/can_loop) on the host, printing the lines the
// image prints (without its measurement lines). usage: can-loop-host [--numeric float]   (float only)
#include <cstdio>
#include <cstring>
#include <optional>

#include "can_loop.hpp"

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--numeric") == 0 && i + 1 < argc && std::strcmp(argv[i + 1], "float") == 0) {
      ++i;
    } else {
      std::fprintf(stderr, "usage: can-loop-host [--numeric float]\n");
      return 2;
    }
  }
  static std::optional<axis_image::CanLoop> loop;  // static: the same storage class as in the image
  int refused = 0;
  for (std::size_t i = 0; i < axis_image::can_loop_case_count(); ++i) {
    loop.emplace();
    if (!loop->start(axis_image::can_loop_case_at(i))) {
      ++refused;
      continue;
    }
    do {
      loop->tick();
      loop->drive();
    } while (loop->host());
    std::fputs(loop->summary().c_str(), stdout);
  }
  return refused == 0 ? 0 : 1;
}
