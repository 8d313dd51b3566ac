#include "identify.hpp"

#include <cstdio>

namespace axis_sim {

int identify_main(int, char**) {
  std::fprintf(stderr, "axis-sim: identify is being built (issue 2/6)\n");
  return 2;
}

}  // namespace axis_sim
