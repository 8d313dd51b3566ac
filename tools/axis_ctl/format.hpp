// How axisctl prints what the axis sends: a STATUS+MOTION pair as text, JSON and a CSV row, the flags by name, an
// ERROR reply's explanation. Pure, no I/O.
#pragma once

#include <cstdint>
#include <string>

#include "firmware/protocol/protocol.hpp"
#include "json_out.hpp"

namespace axisctl {

// One STATUS and the MOTION that followed it, from one node.
struct StatusPair {
  std::uint8_t node = 0;
  firmware::protocol::Status status{};
  firmware::protocol::Motion motion{};
};

const char* state_name(std::uint8_t state);
const char* fault_name(std::uint8_t fault);
// The set flags by name, comma-separated ("profile_active,at_target"), "none" when none is set.
std::string flag_names(std::uint8_t flags);

std::string status_text(const StatusPair& p, double metres_per_count);
// The pair as one JSON object (nlohmann-json), and its compact text.
tools_common::Json status_object(const StatusPair& p, double metres_per_count);
std::string status_json(const StatusPair& p, double metres_per_count);

// stream's CSV: the header (no newline) and one row (no newline). host_time_s is the host clock since the start.
std::string csv_header();
std::string csv_row(const StatusPair& p, double metres_per_count, double host_time_s);

// An ERROR reply in words: the code's name, and for `rejected` the parameter-set rule (firmware::axis::ParamError).
std::string error_text(const firmware::protocol::Reply& error_reply);

}  // namespace axisctl
