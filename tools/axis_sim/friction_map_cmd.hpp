// axis-sim friction-map: the friction table's calibration pass against the simulated plant (9/10).
#pragma once

namespace axis_sim {

int friction_map_main(int argc, char** argv);

}  // namespace axis_sim
