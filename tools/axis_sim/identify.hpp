#pragma once

namespace axis_sim {

// `axis-sim identify`: argv[1] is "identify".
int identify_main(int argc, char** argv);

}  // namespace axis_sim
