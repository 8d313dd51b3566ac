// The host tools' command lines on CLI11 (libcli11-dev): a help formatter that lays options out as the tools always
// did (the option and its value name, then the text word-wrapped to 120 columns under a common column), and the
// mapping of CLI11's parse errors to the tools' own messages. Header-only, like CLI11.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <sstream>
#include <string>

namespace tools_common {

// "  LEFT" padded to `column`, then `text` word-wrapped to `width` columns with continuation lines under its start
// (on a line of its own below LEFT when LEFT does not fit).
inline std::string help_line(const std::string& left, const std::string& text, std::size_t column,
                             std::size_t width = 120) {
  std::ostringstream out;
  const std::string head = "  " + left;
  out << head;
  std::size_t col = head.size();
  if (col + 1 > column && !text.empty()) {
    out << "\n";
    col = 0;
  }
  if (col < column) out << std::string(column - col, ' ');
  col = column;
  std::istringstream words(text);
  std::string word;
  bool first = true;
  while (words >> word) {
    if (!first && col + 1 + word.size() > width) {
      out << "\n" << std::string(column, ' ');
      col = column;
      first = true;
    }
    if (!first) {
      out << ' ';
      ++col;
    }
    out << word;
    col += word.size();
    first = false;
  }
  out << "\n";
  return out.str();
}

class HelpFormatter : public CLI::Formatter {
 public:
  explicit HelpFormatter(std::size_t column) { column_width(column); }
  std::string make_option(const CLI::Option* opt, bool is_positional) const override {
    return help_line(make_option_name(opt, is_positional) + make_option_opts(opt), make_option_desc(opt),
                     get_column_width());
  }
};

// An app with the tools' conventions: the help formatter, `-h, --help`, a repeated option keeps its last value (as
// the hand-written parsers did), and the arguments it does not know left in remaining() for the tool's own message.
inline void configure_app(CLI::App& app, std::size_t column) {
  app.formatter(std::make_shared<HelpFormatter>(column));
  app.set_help_flag("-h,--help", "this text");
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.allow_extras();
}

// CLI11's message for an option whose value is missing ("--node: 1 required TEXT missing") in the tools' words:
// "--node needs a value".
inline std::string cli_error_text(const CLI::ParseError& e) {
  const std::string what = e.what();
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) != nullptr) {
    const auto colon = what.find(':');
    if (colon != std::string::npos && what.find("missing") != std::string::npos) {
      return what.substr(0, colon) + " needs a value";
    }
  }
  return what;
}

}  // namespace tools_common
