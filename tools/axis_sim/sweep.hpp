#pragma once

namespace axis_sim {

// `axis-sim sweep`: argv[1] is "sweep".
int sweep_main(int argc, char** argv);

}  // namespace axis_sim
