#include "render/sequence.h"

#include <cmath>
#include <cstdio>

#include "util/parse.h"

namespace whitted {

Result<TimeRange> parseTimeRange(const std::string& flag, const std::string& text, double fps) {
  size_t colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos)
    return Error{flag + ": expected START:END in seconds, got '" + text + "'"};
  auto start = parseNumber(flag, text.substr(0, colon), -1.0e9, 1.0e9);
  if (!start) return start.error();
  auto end = parseNumber(flag, text.substr(colon + 1), -1.0e9, 1.0e9);
  if (!end) return end.error();
  if (!(*end > *start)) return Error{flag + ": END must be after START, got '" + text + "'"};
  if (!(fps > 0.0) || !std::isfinite(fps)) return Error{flag + ": needs --fps F > 0"};
  return TimeRange{*start, *end, fps};
}

Result<std::vector<double>> frameTimes(const TimeRange& r) {
  std::vector<double> times;
  for (size_t k = 0;; ++k) {
    double t = r.start + static_cast<double>(k) / r.fps;
    if (!(t < r.end)) break;
    if (times.size() == kMaxFrames)
      return Error{"--time-range: more than " + std::to_string(kMaxFrames) + " frames"};
    times.push_back(t);
  }
  return times;
}

namespace {

// Walks the pattern: calls literal(text) for the text between conversions and conversion(width,
// zero) for the frame number's; returns the problem or "".
template <class Literal, class Conversion>
std::string walk(const std::string& p, Literal literal, Conversion conversion) {
  int conversions = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i] != '%') {
      literal(p[i]);
      continue;
    }
    if (i + 1 < p.size() && p[i + 1] == '%') {
      literal('%');
      ++i;
      continue;
    }
    size_t j = i + 1;
    bool zero = j < p.size() && p[j] == '0';
    if (zero) ++j;
    int width = 0;
    while (j < p.size() && p[j] >= '0' && p[j] <= '9' && width <= 16) width = width * 10 + (p[j++] - '0');
    if (j >= p.size() || p[j] != 'd' || width > 16)
      return "'" + p + "': a frame pattern takes %d, %Nd or %0Nd (N <= 16) and %% only";
    if (++conversions > 1) return "'" + p + "': a frame pattern takes one frame number";
    conversion(width, zero);
    i = j;
  }
  return "";
}

}  // namespace

std::string framePatternProblem(const std::string& pattern, bool* hasConversion) {
  bool has = false;
  std::string problem = walk(
      pattern, [](char) {}, [&](int, bool) { has = true; });
  if (hasConversion) *hasConversion = has;
  return problem;
}

std::string framePath(const std::string& pattern, long long k) {
  std::string out;
  walk(
      pattern, [&](char c) { out += c; },
      [&](int width, bool zero) {
        char buf[48];
        std::snprintf(buf, sizeof buf, zero ? "%0*lld" : "%*lld", width, k);
        out += buf;
      });
  return out;
}

}  // namespace whitted
