// axis-sim track: two axes of the XY stage in process following a streamed path; the circular test's report.
#pragma once

namespace axis_sim {

int track_main(int argc, char** argv);

}  // namespace axis_sim
