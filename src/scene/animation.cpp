// The keyframe samplers of glTF 2.0, "Animations" and its Appendix C (interpolation): STEP
// holds a key's value until the next key; LINEAR interpolates componentwise, and rotations by
// spherical linear interpolation along the shorter arc; CUBICSPLINE is the cubic Hermite
// spline through the values with the stored in- and out-tangents scaled by the key interval.
// Rotations are renormalised after interpolation. Outside the keys the end values are held.
#include "scene/animation.h"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace whitted {

std::string trackProblem(const KeyframeTrack& k) {
  if (k.times.empty()) return "no keyframes";
  if (k.comps <= 0) return "no components";
  for (size_t i = 0; i < k.times.size(); ++i) {
    if (!std::isfinite(k.times[i])) return "keyframe time " + std::to_string(i) + " is not finite";
    if (i > 0 && !(k.times[i] > k.times[i - 1]))
      return "keyframe times do not increase (key " + std::to_string(i) + ")";
  }
  size_t per = size_t(k.comps) * (k.interpolation == Interpolation::CubicSpline ? 3 : 1);
  if (k.values.size() != k.times.size() * per)
    return "the sampler has " + std::to_string(k.times.size()) + " input keys but " +
           std::to_string(k.values.size() / per) + (k.values.size() % per ? "+" : "") + " output values";
  for (size_t i = 0; i < k.values.size(); ++i)
    if (!std::isfinite(k.values[i])) return "keyframe value " + std::to_string(i / per) + " is not finite";
  return "";
}

namespace {

// Spherical linear interpolation of unit quaternions a, b (x, y, z, w) along the shorter arc.
void slerp(const float* a, const float* bIn, double s, float* out) {
  double b[4] = {bIn[0], bIn[1], bIn[2], bIn[3]};
  double d = double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2] + double(a[3]) * b[3];
  if (d < 0.0) {  // q and -q are the same rotation: take the shorter way round
    d = -d;
    for (double& c : b) c = -c;
  }
  double wa, wb;
  if (d > 0.9995) {  // nearly parallel: slerp's weights tend to the linear ones
    wa = 1.0 - s;
    wb = s;
  } else {
    double theta = std::acos(std::min(d, 1.0));
    double sinTheta = std::sin(theta);
    wa = std::sin((1.0 - s) * theta) / sinTheta;
    wb = std::sin(s * theta) / sinTheta;
  }
  for (int c = 0; c < 4; ++c) out[c] = static_cast<float>(wa * a[c] + wb * b[c]);
}

void normalizeQuat(float* q) {
  double l = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2] + double(q[3]) * q[3]);
  if (!(l > 0.0) || !std::isfinite(l)) {
    q[0] = q[1] = q[2] = 0.0f;
    q[3] = 1.0f;
    return;
  }
  for (int c = 0; c < 4; ++c) q[c] = static_cast<float>(q[c] / l);
}

}  // namespace

void sampleTrack(const KeyframeTrack& k, double t, float* out) {
  const size_t n = k.times.size(), comps = size_t(k.comps);
  const bool cubic = k.interpolation == Interpolation::CubicSpline;
  const size_t stride = cubic ? 3 * comps : comps, valueAt = cubic ? comps : 0;
  auto value = [&](size_t key) { return &k.values[key * stride + valueAt]; };
  if (n == 1 || t <= k.times.front() || !(t < k.times.back())) {
    const float* v = value(n == 1 || t <= k.times.front() ? 0 : n - 1);
    std::copy(v, v + comps, out);
    if (k.rotation) normalizeQuat(out);
    return;
  }
  // The key interval [times[i], times[i + 1]) holding t.
  size_t i = size_t(std::upper_bound(k.times.begin(), k.times.end(), float(t)) - k.times.begin());
  i = std::clamp<size_t>(i, 1, n - 1) - 1;
  while (i + 1 < n - 1 && t >= k.times[i + 1]) ++i;  // t between a float key and its rounding
  while (i > 0 && t < k.times[i]) --i;
  const double t0 = k.times[i], t1 = k.times[i + 1], dt = t1 - t0;
  const double s = std::clamp((t - t0) / dt, 0.0, 1.0);
  switch (k.interpolation) {
    case Interpolation::Step: std::copy(value(i), value(i) + comps, out); break;
    case Interpolation::Linear:
      if (k.rotation) {
        slerp(value(i), value(i + 1), s, out);
      } else {
        for (size_t c = 0; c < comps; ++c)
          out[c] = static_cast<float>((1.0 - s) * value(i)[c] + s * value(i + 1)[c]);
      }
      break;
    case Interpolation::CubicSpline: {
      const float* v0 = value(i);
      const float* b0 = &k.values[i * stride + 2 * comps];  // out-tangent of key i
      const float* v1 = value(i + 1);
      const float* a1 = &k.values[(i + 1) * stride];  // in-tangent of key i + 1
      double s2 = s * s, s3 = s2 * s;
      double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
      for (size_t c = 0; c < comps; ++c)
        out[c] = static_cast<float>(h00 * v0[c] + h10 * dt * b0[c] + h01 * v1[c] + h11 * dt * a1[c]);
      break;
    }
  }
  if (k.rotation) normalizeQuat(out);
}

bool parseInterpolation(const std::string& name, Interpolation& out) {
  std::string n = name;
  for (char& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (n == "step") out = Interpolation::Step;
  else if (n == "linear") out = Interpolation::Linear;
  else if (n == "cubicspline") out = Interpolation::CubicSpline;
  else return false;
  return true;
}

}  // namespace whitted
