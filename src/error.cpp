// error.cpp — composes Error's one-line description: "<file>: <location>: <message>".
#include "phongrt/error.h"

#include <algorithm>
#include <cctype>
#include <vector>

namespace phongrt {
namespace {

// Text as it reads on one line: control characters (a hostile file name's newline) as \xNN escapes.
std::string escaped(const std::string& name) {
  std::string text;
  for (const char c : name) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      text += {'\\', 'x', kHex[byte >> 4], kHex[byte & 15]};
    } else {
      text += c;
    }
  }
  return text;
}

// A message on one line: a library's multi-line report (OpenImageIO stacks one line per layer that saw the
// fault) becomes its distinct non-empty lines joined by "; ", other control characters escaped.
std::string one_line(const std::string& message) {
  std::vector<std::string> lines;
  size_t from = 0;
  while (from <= message.size()) {
    const size_t end = std::min(message.find('\n', from), message.size());
    std::string line = message.substr(from, end - from);
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    if (!line.empty() && std::find(lines.begin(), lines.end(), line) == lines.end()) lines.push_back(escaped(line));
    from = end + 1;
  }
  std::string text;
  for (const std::string& line : lines) text += (text.empty() ? "" : "; ") + line;
  return text;
}

std::string describe(const std::string& file, const std::string& location, const std::string& message) {
  std::string text;
  if (!file.empty()) text += escaped(file) + ": ";
  if (!location.empty()) text += escaped(location) + ": ";
  return text + message;
}

}  // namespace

Error::Error(std::string file, std::string location, std::string message, ErrorKind kind)
    : std::runtime_error(describe(file, location, one_line(message))),
      file_(std::move(file)),
      location_(std::move(location)),
      message_(one_line(message)),
      kind_(kind) {}

}  // namespace phongrt
