// cli/cli_util.cpp — the shared flag parsers: strict, whole-string, one-line errors.
#include "cli_util.h"

#include "phongrt/error.h"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <cmath>

namespace phongrt::cli {
namespace {

// Parses all of [first, last) as a number, or fails.
template <typename T>
bool parse_whole(const char* first, const char* last, T& value) {
  if (first == last) return false;
  if (*first == '+') ++first;  // from_chars takes no leading '+'
  const auto [end, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && end == last;
}

}  // namespace

Vec3 parse_vec3(const std::string& text, const std::string& flag) {
  Vec3 v(0.0f);
  const char* p = text.data();
  const char* end = p + text.size();
  for (int i = 0; i < 3; ++i) {
    const char* comma = i < 2 ? std::find(p, end, ',') : end;
    if ((i < 2 && comma == end) || !parse_whole(p, comma, v[i]) || !std::isfinite(v[i])) {
      throw Error("", flag, "expected three numbers x,y,z, got '" + text + "'");
    }
    p = comma + (i < 2 ? 1 : 0);
  }
  return v;
}

int parse_clock_minutes(const std::string& text, const std::string& flag) {
  const size_t colon = text.find(':');
  int hour = -1, minute = -1;
  const char* s = text.data();
  if (colon == std::string::npos || colon < 1 || colon > 2 || text.size() != colon + 3 || s[0] == '+' ||
      s[colon + 1] == '+' || !parse_whole(s, s + colon, hour) || !parse_whole(s + colon + 1, s + text.size(), minute) ||
      hour < 0 || hour > 23 || minute < 0 || minute > 59) {
    throw Error("", flag, "expected a local time HH:MM from 00:00 to 23:59, got '" + text + "'");
  }
  return hour * 60 + minute;
}

CivilDate parse_date(const std::string& text, const std::string& flag) {
  if (text.size() != 10 || text[4] != '-' || text[7] != '-') {
    throw Error("", flag, "expected a date YYYY-MM-DD, got '" + text + "'");
  }
  try {
    const CivilTime t = parse_civil_time(text);
    return {t.year, t.month, t.day};
  } catch (const Error& e) {
    throw Error("", flag, "expected a valid date YYYY-MM-DD, got '" + text + "' (" + e.message() + ")");
  }
}

std::pair<int, int> parse_slice(const std::string& text, const std::string& flag) {
  const size_t slash = text.find('/');
  int i = 0, n = 0;
  const char* s = text.data();
  if (slash == std::string::npos || s[0] == '+' || (slash + 1 < text.size() && s[slash + 1] == '+') ||
      !parse_whole(s, s + slash, i) || !parse_whole(s + slash + 1, s + text.size(), n) || n < 1 || i < 1 || i > n) {
    throw Error("", flag, "expected a slice i/n with 1 <= i <= n, got '" + text + "'");
  }
  return {i, n};
}

uint64_t parse_byte_size(const std::string& text, const std::string& flag) {
  static constexpr std::pair<char, uint64_t> kSuffixes[] = {{'K', 1ull << 10}, {'M', 1ull << 20}, {'G', 1ull << 30},
                                                            {'T', 1ull << 40}};
  uint64_t scale = 1;
  size_t digits = text.size();
  for (const auto& [suffix, value] : kSuffixes) {
    if (!text.empty() && std::toupper(static_cast<unsigned char>(text.back())) == suffix) {
      scale = value;
      --digits;
    }
  }
  double number = 0.0;
  if (!parse_whole(text.data(), text.data() + digits, number) || !(number > 0.0) ||
      number * static_cast<double>(scale) > 9e18) {
    throw Error("", flag, "expected a size like 8G, 512M, 100K or a number of bytes, got '" + text + "'");
  }
  return static_cast<uint64_t>(number * static_cast<double>(scale));
}

}  // namespace phongrt::cli
