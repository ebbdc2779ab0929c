// Statistics of repeated measurements (the bench's and the trade-off study's timings).
#pragma once

#include <algorithm>
#include <vector>

namespace whitted {

// The median of `v`, the mean of the middle two for an even count; -1 when empty.
inline double median(std::vector<double> v) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace whitted
