#include "json_out.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace tools_common {

Json json_number(double x, int digits) {
  if (!std::isfinite(x)) return nullptr;
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, x);
  // The shortest text of the parsed value (what nlohmann-json prints) has at most `digits` digits.
  return std::strtod(b, nullptr);
}

std::string json_text(const Json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace tools_common
