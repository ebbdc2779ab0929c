// lib/ambient.glsl on the device against src/ref/shading.cpp (every form, every normal
// orientation, NaN and Inf), and the reference against docs/MODEL.md's closed forms: A, (A+B)/2, B
// at θ = 0, π/2, π; weight on A at 45°: 0.646 (paper) against 0.854 (exact); and a
// Monte Carlo check that cosine-weighted rays into skyRadiance average to ambientExact.
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "harness.h"
#include "ref/shading.h"

namespace {

using glm::vec3;
using glm::vec4;
namespace ref = whitted::ref;
using whitted::test::near;

struct ShadeIn {
  vec4 n{0.0f};
  vec4 up{0.0f};
  vec4 a{0.0f};
  vec4 b{0.0f};
  vec4 dir{0.0f};
};
struct ShadeOut {
  vec4 constant, paper, exact, sky, selected;
};
static_assert(sizeof(ShadeIn) == 80 && sizeof(ShadeOut) == 80);

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

vec3 randomUnit(std::mt19937& g) {
  std::normal_distribution<float> nd(0.0f, 1.0f);
  for (;;) {
    vec3 v(nd(g), nd(g), nd(g));
    float l = glm::length(v);
    if (l > 1e-3f) return v / l;
  }
}

using ShaderShadeAmbient = whitted::test::GpuTest;

TEST_F(ShaderShadeAmbient, EveryFormMatchesReference) {
  std::mt19937 g(31337);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<ShadeIn> in;
  for (int i = 0; i < 40000; ++i) {
    vec3 up = i % 2 ? vec3(0.0f, 1.0f, 0.0f) : randomUnit(g);
    vec3 n = randomUnit(g);
    if (i % 9 == 0) n = up;
    if (i % 9 == 1) n = -up;
    if (i % 9 == 2) n = glm::normalize(glm::cross(up, randomUnit(g)));  // on the horizon
    vec3 dir = i % 13 == 0 ? glm::normalize(glm::cross(up, randomUnit(g))) : randomUnit(g);
    in.push_back({vec4(n, float(i % 4)), vec4(up, 0.0f),
                  vec4(4.0f * u01(g), 4.0f * u01(g), 4.0f * u01(g), 0.0f), vec4(u01(g), u01(g), u01(g), 0.0f),
                  vec4(dir, 0.0f)});
  }
  const size_t badFirst = in.size();
  for (float bad : {kNaN, kInf, -kInf})
    for (int field = 0; field < 4; ++field) {
      ShadeIn s{vec4(0.0f, 0.0f, 1.0f, 1.0f), vec4(0.0f, 1.0f, 0.0f, 0.0f), vec4(1.0f), vec4(0.5f),
                vec4(0.0f, 1.0f, 0.0f, 0.0f)};
      if (field == 0) s.n.x = bad;
      if (field == 1) s.up.y = bad;
      if (field == 2) s.a.z = bad;
      if (field == 3) s.dir.x = bad;
      for (int mode = 0; mode < 4; ++mode) {
        s.n.w = float(mode);
        in.push_back(s);
      }
    }
  auto dev = whitted::test::runShader<ShadeIn, ShadeOut>("test_shade_ambient", in);
  // Products, sums and one sqrt: lavapipe agrees bit for bit (measured); relative 8 ulps
  // (2^-21) plus absolute 1e-7 (blends of A and B near weight 0) leaves room for fused
  // multiply-adds elsewhere. skyRadiance is a selection: exact.
  size_t bad = 0, inexact = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    const ShadeIn& s = in[i];
    vec3 n(s.n), up(s.up), a(s.a), b(s.b);
    vec3 cpu[5] = {ref::ambientConstant(a, b), ref::ambientPaper(n, up, a, b), ref::ambientExact(n, up, a, b),
                   ref::skyRadiance(vec3(s.dir), up, a, b),
                   ref::ambientIllumination(uint32_t(s.n.w), n, up, a, b)};
    const vec4* out[5] = {&dev[i].constant, &dev[i].paper, &dev[i].exact, &dev[i].sky, &dev[i].selected};
    bool ok = true;
    for (int f = 0; f < 5; ++f)
      for (int k = 0; k < 3; ++k) {
        if (!((*out[f])[k] == cpu[f][k] || (std::isnan((*out[f])[k]) && std::isnan(cpu[f][k])))) ++inexact;
        if (f == 3) {
          ok = ok && ((*out[f])[k] == cpu[f][k] || (std::isnan((*out[f])[k]) && std::isnan(cpu[f][k])));
        } else {
          ok = ok && near((*out[f])[k], cpu[f][k], 0x1p-21f, 1e-7f);
          if (i < badFirst || f == 1 || f == 2) ok = ok && std::isfinite((*out[f])[k]);
        }
      }
    if (!ok && ++bad <= 8)
      ADD_FAILURE() << "ambient mismatch at " << i << ": " << whitted::test::words(s) << "\n  device "
                    << whitted::test::words(dev[i]);
  }
  EXPECT_EQ(bad, 0u);
  std::printf("  [measured] ambient forms: %zu of %zu device values not bit-identical to the CPU\n", inexact,
              in.size() * 15);
}

TEST(ShaderShadeAmbientReference, ClosedFormsOfModel) {
  vec3 up(0.0f, 0.0f, 1.0f), a(1.0f, 0.0f, 0.0f), b(0.0f, 1.0f, 0.0f);
  auto at = [&](double theta) { return vec3(float(std::sin(theta)), 0.0f, float(std::cos(theta))); };
  const double pi = 3.14159265358979323846;
  for (auto f : {ref::ambientPaper, ref::ambientExact}) {
    vec3 l0 = f(at(0.0), up, a, b), l90 = f(at(pi / 2), up, a, b), l180 = f(at(pi), up, a, b);
    EXPECT_NEAR(l0.x, 1.0f, 1e-6f);
    EXPECT_NEAR(l0.y, 0.0f, 1e-6f);
    EXPECT_NEAR(l90.x, 0.5f, 1e-6f);
    EXPECT_NEAR(l90.y, 0.5f, 1e-6f);
    EXPECT_NEAR(l180.x, 0.0f, 1e-6f);
    EXPECT_NEAR(l180.y, 1.0f, 1e-6f);
  }
  // docs/MODEL.md: weight on A at 45 degrees, 1 - sin(45°)/2 = 0.646 and (1 + cos 45°)/2 = 0.854.
  EXPECT_NEAR(ref::ambientPaper(at(pi / 4), up, a, b).x, 0.646f, 5e-4f);
  EXPECT_NEAR(ref::ambientExact(at(pi / 4), up, a, b).x, 0.854f, 5e-4f);
  EXPECT_EQ(ref::ambientConstant(a, b), vec3(0.5f, 0.5f, 0.0f));
  EXPECT_EQ(ref::skyRadiance(up, up, a, b), a);
  EXPECT_EQ(ref::skyRadiance(vec3(1.0f, 0.0f, 0.0f), up, a, b), b);  // the horizon is ground
  EXPECT_EQ(ref::ambientIllumination(gpu::kAmbientPaper, at(1.0), up, a, b),
            ref::ambientPaper(at(1.0), up, a, b));
}

// Traced ambient is unbiased for the exact form: the mean of skyRadiance over cosine-weighted
// directions (lib/sampling.glsl, keyed by lib/random.glsl) is ((1+cosθ)/2) A + ((1-cosθ)/2) B.
TEST(ShaderShadeAmbientReference, TracedAmbientAveragesToExact) {
  vec3 up(0.0f, 0.0f, 1.0f), a(1.0f, 0.0f, 0.0f), b(0.0f, 1.0f, 0.0f);
  for (double theta : {0.0, 0.5, 1.2, 1.5707963, 2.4, 3.1}) {
    vec3 n(float(std::sin(theta)), 0.0f, float(std::cos(theta)));
    const int m = 200000;
    double sum = 0.0;
    for (int k = 0; k < m; ++k) {
      vec3 dir = ref::sampleCosineHemisphere(n, ref::random2(glm::uvec4(7u, 11u, uint32_t(k), 3u)));
      sum += ref::skyRadiance(dir, up, a, b).x;
    }
    double expect = ref::ambientExact(n, up, a, b).x;
    // Bernoulli samples: standard error sqrt(p(1-p)/m) <= 1.1e-3; allow 4 of them.
    EXPECT_NEAR(sum / m, expect, 4.5e-3) << "theta " << theta;
  }
}

}  // namespace
