// The host tools' JSON output, on nlohmann-json (nlohmann-json3-dev): objects keep their fields in insertion order
// (ordered_json), numbers keep the precision each tool documents.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace tools_common {

using Json = nlohmann::ordered_json;

// x as a JSON number rounded to `digits` significant digits (what printf's %.<digits>g printed before the move to
// nlohmann-json: the number a reader gets is the same, only its spelling may differ, e.g. 2 prints as 2.0). JSON has
// no infinity or NaN: both are null.
Json json_number(double x, int digits = 9);

// The text of j: one line with `indent` < 0, else one field per line indented by `indent`. Strings that are not
// valid UTF-8 print with U+FFFD instead of throwing.
std::string json_text(const Json& j, int indent = -1);

}  // namespace tools_common
