#include "format.hpp"

#include <cstdio>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/params.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "values.hpp"

namespace axisctl {
namespace {

namespace protocol = firmware::protocol;

struct FlagName {
  std::uint8_t bit;
  const char* name;
};
constexpr FlagName kFlags[] = {
    {protocol::kFlagProfileActive, "profile_active"}, {protocol::kFlagAtTarget, "at_target"},
    {protocol::kFlagHostTimeout, "host_timeout"},     {protocol::kFlagBusWarning, "bus_warning"},
    {protocol::kFlagNodeConflict, "node_conflict"},   {protocol::kFlagErrorsSuppressed, "errors_suppressed"},
    {protocol::kFlagStreamActive, "stream_active"},   {protocol::kFlagStreamHeld, "stream_held"},
};

}  // namespace

const char* state_name(std::uint8_t state) {
  return firmware::axis::to_string(static_cast<firmware::axis::AxisState>(state));
}
const char* fault_name(std::uint8_t fault) {
  return firmware::axis::to_string(static_cast<firmware::axis::Fault>(fault));
}

std::string flag_names(std::uint8_t flags) {
  std::string out;
  for (const auto& f : kFlags) {
    if ((flags & f.bit) == 0) continue;
    if (!out.empty()) out += ",";
    out += f.name;
  }
  const auto unknown = static_cast<std::uint8_t>(flags & ~protocol::kFlagsDefined);
  if (unknown != 0) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%02x", unknown);
    if (!out.empty()) out += ",";
    out += buf;
  }
  return out.empty() ? "none" : out;
}

std::string status_text(const StatusPair& p, double metres_per_count) {
  const auto& s = p.status;
  const auto& m = p.motion;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "node        %u\n"
                "state       %s\n"
                "fault       %s\n"
                "flags       %s (0x%02x)\n"
                "last_error  %s\n"
                "position    %ld counts = %.9g m\n"
                "velocity    %.4f m/s\n"
                "u           %.2f N\n"
                "u_c         %.2f N\n"
                "tick        %u\n",
                p.node, state_name(s.state), fault_name(s.fault), flag_names(s.flags).c_str(), s.flags,
                protocol::to_string(s.last_error), static_cast<long>(s.position_counts),
                counts_to_metres(s.position_counts, metres_per_count), static_cast<double>(m.velocity_mps),
                static_cast<double>(m.u), static_cast<double>(m.u_c), m.tick);
  return buf;
}

tools_common::Json status_object(const StatusPair& p, double metres_per_count) {
  using tools_common::json_number;
  const auto& s = p.status;
  const auto& m = p.motion;
  tools_common::Json flags = tools_common::Json::array();
  for (const auto& f : kFlags) {
    if ((s.flags & f.bit) != 0) flags.push_back(f.name);
  }
  return {{"node", p.node},
          {"state", state_name(s.state)},
          {"fault", fault_name(s.fault)},
          {"flags", s.flags},
          {"flag_names", flags},
          {"last_error", protocol::to_string(s.last_error)},
          {"position_counts", s.position_counts},
          {"position_m", json_number(counts_to_metres(s.position_counts, metres_per_count))},
          {"velocity_mps", json_number(static_cast<double>(m.velocity_mps))},
          {"u_N", json_number(static_cast<double>(m.u))},
          {"u_c_N", json_number(static_cast<double>(m.u_c))},
          {"tick", m.tick}};
}

std::string status_json(const StatusPair& p, double metres_per_count) {
  return tools_common::json_text(status_object(p, metres_per_count));
}

std::string csv_header() {
  return "host_time_s,node,tick,state,fault,flags,last_error,position_counts,position_m,velocity_mps,u_N,u_c_N";
}

std::string csv_row(const StatusPair& p, double metres_per_count, double host_time_s) {
  const auto& s = p.status;
  const auto& m = p.motion;
  char buf[320];
  std::snprintf(buf, sizeof buf, "%.6f,%u,%u,%s,%s,%u,%s,%ld,%.9g,%.4f,%.2f,%.2f", host_time_s, p.node, m.tick,
                state_name(s.state), fault_name(s.fault), s.flags, protocol::to_string(s.last_error),
                static_cast<long>(s.position_counts), counts_to_metres(s.position_counts, metres_per_count),
                static_cast<double>(m.velocity_mps), static_cast<double>(m.u), static_cast<double>(m.u_c));
  return buf;
}

std::string error_text(const protocol::Reply& r) {
  std::string text = protocol::to_string(r.error);
  if (r.error == protocol::ErrorCode::rejected) {
    text += std::string(": ") + firmware::axis::to_string(static_cast<firmware::axis::ParamError>(r.error_detail));
  }
  if (r.error == protocol::ErrorCode::stream_refused) {
    text += std::string(": ") + firmware::axis::to_string(static_cast<firmware::axis::StreamPush>(r.error_detail));
  }
  if (const auto* info = protocol::find_param(r.error_param);
      info != nullptr && (r.error_command == static_cast<std::uint8_t>(protocol::Command::set_param) ||
                          r.error_command == static_cast<std::uint8_t>(protocol::Command::get_param))) {
    text += std::string(" (parameter ") + info->name + ")";
  }
  return text;
}

}  // namespace axisctl
