// Parsing of command-line values, written once for every option of every command: the whole
// text must be the value (no trailing characters, finite numbers), within the option's range.
// Errors name the flag, e.g. "--spp: 0 is out of range [1, 4096]".
#pragma once

#include <string>

#include "util/result.h"

namespace whitted {

// An integer in [lo, hi].
Result<long long> parseInteger(const std::string& flag, const std::string& text, long long lo, long long hi);

// A finite number in [lo, hi]; an open end excludes its bound: (lo, hi].
Result<double> parseNumber(const std::string& flag, const std::string& text, double lo, double hi,
                           bool openLo = false, bool openHi = false);

// One of the words of `choices` ("hard|soft|area"): its index.
Result<int> parseChoice(const std::string& flag, const std::string& text, const std::string& choices);

// Stores a parsed value in `dst` (converted to its type), or passes the parse error on.
template <class T, class R>
Status store(T& dst, const Result<R>& r) {
  if (!r) return r.error();
  dst = static_cast<T>(r.value());
  return okStatus();
}

// The range as --help shows it: "1-4096" for integers, "[0, 1]" or "(0, 180)" for numbers.
std::string rangeText(double lo, double hi, bool integer, bool openLo = false, bool openHi = false);

}  // namespace whitted
