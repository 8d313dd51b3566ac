// axis-sim track: two axes of the XY stage in process following a streamed path; the circular test's report. The
// report's JSON and table are shared with axisctl track (the same circle over CAN), so that the two print the same
// fields.
#pragma once

#include "json_out.hpp"
#include "track_run.hpp"

namespace axis_sim {

int track_main(int argc, char** argv);

// The report as one JSON object (fields: docs/tracking.md) and as the table axis-sim track prints (`tool` names the
// program in its first line).
tools_common::Json track_report_json(const TrackConfig& tc, const TrackResult& r);
tools_common::Json track_stream_json(const firmware::axis::StreamCounters& c);
void print_track_table(const char* tool, const TrackConfig& tc, const TrackResult& r);

}  // namespace axis_sim
