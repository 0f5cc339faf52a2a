// cli/cli_util.h — small parsers the subcommands share: "x,y,z" vectors, local "HH:MM" times, dates,
// "i/n" slices and byte sizes.
#pragma once

#include "phongrt/math.h"
#include "phongrt/timezone.h"

#include <cstdint>
#include <string>
#include <utility>

namespace phongrt::cli {

/// "1.5,0,-2" → Vec3; throws Error naming `flag` for anything but three finite numbers.
Vec3 parse_vec3(const std::string& text, const std::string& flag);

/// Local "HH:MM" (00:00..23:59, one- or two-digit hour) → minutes after midnight; throws Error naming `flag`.
int parse_clock_minutes(const std::string& text, const std::string& flag);

/// "YYYY-MM-DD" → a valid Gregorian date; throws Error naming `flag`.
CivilDate parse_date(const std::string& text, const std::string& flag);

/// "i/n" with 1 ≤ i ≤ n → {i, n}; throws Error naming `flag`.
std::pair<int, int> parse_slice(const std::string& text, const std::string& flag);

/// "8G", "512M", "100K" (any case) or a number of bytes → bytes; throws Error naming `flag`.
uint64_t parse_byte_size(const std::string& text, const std::string& flag);

}  // namespace phongrt::cli
