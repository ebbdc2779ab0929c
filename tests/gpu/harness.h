// The shader unit-test harness: run one GLSL function on the device over a buffer of inputs and
// compare every result with a CPU reference.
//
// A test shader tests/shader/test_NAME.comp includes "harness.glsl" (local size, the push
// constants with the input count and up to four extra buffer addresses), declares its input
// array at binding kBindingTestIn and output array at kBindingTestOut, and calls the function
// under test for index gl_GlobalInvocationID.x < harness.count. On the host:
//
//   auto dev = test::runShader<In, Out>("test_NAME", inputs);
//   test::compare("NAME", inputs, dev, cpuFunction, closeEnough);
//
// compare() evaluates the CPU reference for every input, counts mismatches and prints the first
// few with the input, the device result and the CPU result.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "vk/buffer.h"
#include "vk/context.h"
#include "vk/pipeline.h"

namespace whitted::test {

// The context every device test shares: validation layer on, messages counted.
vk::Context& gpu();

// Inputs evaluated by the harness so far (printed at the end of the run).
uint64_t& harnessInputCount();

// A device test fixture that fails the test on any validation message emitted during it.
class GpuTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;

 private:
  uint32_t messagesBefore_ = 0;
};

// Matches the push constant block of tests/shader/harness.glsl.
struct HarnessPush {
  uint32_t count = 0;
  uint32_t pad = 0;
  uint64_t extra[4] = {0, 0, 0, 0};  // buffer device addresses for the shader's use
};

std::vector<uint8_t> runShaderBytes(const char* shader, const void* in, size_t inBytes, size_t count,
                                    size_t outBytes, const HarnessPush& push);

// Runs tests/shader/<shader>.comp over `in`; `outPerIn` outputs per input.
template <class In, class Out>
std::vector<Out> runShader(const char* shader, const std::vector<In>& in, HarnessPush push = {},
                           size_t outPerIn = 1) {
  auto bytes = runShaderBytes(shader, in.data(), in.size() * sizeof(In), in.size(),
                              in.size() * outPerIn * sizeof(Out), push);
  std::vector<Out> out(in.size() * outPerIn);
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(Out));
  harnessInputCount() += in.size();
  return out;
}

// A device-visible buffer the test keeps alive while the shader reads it through its address.
template <class T>
vk::Buffer uploadForTest(const std::vector<T>& data) {
  auto b = vk::createBufferWith(gpu(), data);
  if (!b) throw std::runtime_error(b.error().message);
  return std::move(b.value());
}

// Prints a value as its 32-bit words read as floats (every shared struct is made of 4-byte
// scalars), for failure messages.
template <class T>
std::string words(const T& v) {
  static_assert(sizeof(T) % 4 == 0);
  std::ostringstream s;
  s.precision(9);
  const auto* f = reinterpret_cast<const float*>(&v);
  s << "[";
  for (size_t i = 0; i < sizeof(T) / 4; ++i) s << (i ? ", " : "") << f[i];
  s << "]";
  return s.str();
}

// Compares device results with the CPU reference `ref(in) -> Out` using `close(dev, cpu)`.
// Returns the number of mismatches; the first 8 are printed.
template <class In, class Out, class Ref, class Close>
size_t compare(const char* what, const std::vector<In>& in, const std::vector<Out>& dev, Ref&& ref,
               Close&& close) {
  size_t bad = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    Out cpu = ref(in[i]);
    if (close(dev[i], cpu)) continue;
    if (++bad <= 8)
      ADD_FAILURE() << what << " mismatch at input " << i << "\n  input:  " << words(in[i])
                    << "\n  device: " << words(dev[i]) << "\n  cpu:    " << words(cpu);
  }
  if (bad > 8) ADD_FAILURE() << what << ": " << bad << " mismatches in all of " << in.size();
  return bad;
}

// Relative-or-absolute closeness: |a - b| <= abs + rel * max(|a|, |b|); NaN equals only NaN.
bool near(float a, float b, float rel, float abs);
// Distance in units in the last place between two floats of the same sign (large if not).
uint32_t ulpDistance(float a, float b);

}  // namespace whitted::test
