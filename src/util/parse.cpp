#include "util/parse.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <vector>

namespace whitted {

namespace {

std::vector<std::string> words(const std::string& choices) {
  std::vector<std::string> out;
  std::stringstream ss(choices);
  std::string w;
  while (std::getline(ss, w, '|')) out.push_back(w);
  return out;
}

}  // namespace

std::string rangeText(double lo, double hi, bool integer, bool openLo, bool openHi) {
  std::ostringstream s;
  if (integer) {
    s << static_cast<long long>(lo) << "-" << static_cast<long long>(hi);
  } else {
    s << (openLo ? "(" : "[") << lo << ", " << hi << (openHi ? ")" : "]");
  }
  return s.str();
}

Result<long long> parseInteger(const std::string& flag, const std::string& text, long long lo, long long hi) {
  errno = 0;
  char* end = nullptr;
  long long x = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0)
    return Error{flag + ": expected an integer, got '" + text + "'"};
  if (x < lo || x > hi)
    return Error{flag + ": " + text + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                 "]"};
  return x;
}

Result<double> parseNumber(const std::string& flag, const std::string& text, double lo, double hi,
                           bool openLo, bool openHi) {
  errno = 0;
  char* end = nullptr;
  double x = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0 || !std::isfinite(x))
    return Error{flag + ": expected a number, got '" + text + "'"};
  if (x < lo || x > hi || (openLo && x == lo) || (openHi && x == hi))
    return Error{flag + ": " + text + " is out of range " + rangeText(lo, hi, false, openLo, openHi)};
  return x;
}

Result<int> parseChoice(const std::string& flag, const std::string& text, const std::string& choices) {
  std::vector<std::string> w = words(choices);
  std::string list;
  for (size_t i = 0; i < w.size(); ++i) {
    if (w[i] == text) return static_cast<int>(i);
    list += (i == 0 ? "" : i + 1 == w.size() ? " or " : ", ") + w[i];
  }
  return Error{flag + ": expected " + list + ", got '" + text + "'"};
}

}  // namespace whitted
