// axis-sim drift-run: the firmware's adapted estimates over a long run on a plant whose friction drifts (9/10).
#pragma once

namespace axis_sim {

int drift_run_main(int argc, char** argv);

}  // namespace axis_sim
