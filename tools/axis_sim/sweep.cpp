#include "sweep.hpp"

#include <cstdio>

namespace axis_sim {

int sweep_main(int, char**) {
  std::fprintf(stderr, "axis-sim: sweep is being built (issue 2/6)\n");
  return 2;
}

}  // namespace axis_sim
