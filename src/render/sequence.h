// Sequences of frames: the times of `render --time-range START:END --fps F` and the printf
// patterns of frame numbers in output names ("out/frame_%04d.png").
#pragma once

#include <string>
#include <vector>

#include "util/result.h"

namespace whitted {

// Parses "START:END" (seconds, START < END, both finite) for the frames START + k / fps.
struct TimeRange {
  double start = 0.0, end = 0.0, fps = 0.0;
};
Result<TimeRange> parseTimeRange(const std::string& flag, const std::string& text, double fps);

// The frame times START + k / fps for every k with START + k / fps < END (END excluded), at
// most kMaxFrames of them (an error past it).
inline constexpr size_t kMaxFrames = 1000000;
Result<std::vector<double>> frameTimes(const TimeRange& range);

// A frame-name pattern holds at most one conversion of the frame number, %d or %Nd or %0Nd
// (N <= 16), and %% for a percent sign. Returns what is wrong with `pattern` ("" if nothing),
// and whether it has the conversion.
std::string framePatternProblem(const std::string& pattern, bool* hasConversion);
// The pattern with frame number `k` in place of its conversion and % for %%.
std::string framePath(const std::string& pattern, long long k);

}  // namespace whitted
