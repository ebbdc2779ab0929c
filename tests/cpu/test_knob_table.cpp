// The knob table (render/settings.cpp knobTable()): every knob documented, every default that is
// a value parses to the default of RenderSettings, and applyKnob parses with the table's ranges.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "render/settings.h"
#include "util/parse.h"

namespace {

using whitted::KnobInfo;
using whitted::KnobRange;

TEST(KnobTable, EveryKnobIsDocumentedOnce) {
  std::set<std::string> flags;
  for (const KnobInfo& k : whitted::knobTable()) {
    EXPECT_EQ(std::string(k.flag).rfind("--", 0), 0u) << k.flag;
    EXPECT_TRUE(flags.insert(k.flag).second) << k.flag << " twice";
    EXPECT_STRNE(k.value, "") << k.flag;
    EXPECT_STRNE(k.help, "") << k.flag;
    EXPECT_STRNE(k.defaultText, "") << k.flag;
    EXPECT_NE(k.use, 0u) << k.flag;
    EXPECT_NE(k.apply, nullptr) << k.flag;
  }
}

// A default that is a value ("16", "soft") must be RenderSettings' own default; one that starts
// with "the " describes a default that no value gives (the scene's camera, the file's background).
TEST(KnobTable, DefaultsAreRenderSettingsDefaults) {
  int values = 0;
  for (const KnobInfo& k : whitted::knobTable()) {
    if (std::string(k.defaultText).rfind("the ", 0) == 0) continue;
    whitted::RenderSettings s;
    bool known = false;
    whitted::Status st = whitted::applyKnob(s, k.flag, k.defaultText, &known);
    ASSERT_TRUE(known);
    ASSERT_TRUE(st.ok()) << k.flag << " " << k.defaultText << ": " << st.error().message;
    EXPECT_TRUE(s == whitted::RenderSettings{})
        << k.flag << " " << k.defaultText << " is not the default of RenderSettings";
    ++values;
  }
  EXPECT_GE(values, 15);
}

// The ends of every numeric range are accepted, one step beyond them refused, naming the flag.
TEST(KnobTable, RangesAreWhatApplyKnobAccepts) {
  for (const KnobInfo& k : whitted::knobTable()) {
    if (k.range.kind != KnobRange::Kind::Integer) continue;
    for (double v : {k.range.lo, k.range.hi, k.range.lo - 1, k.range.hi + 1}) {
      whitted::RenderSettings s;
      bool known = false;
      std::string text = std::to_string(static_cast<long long>(v));
      whitted::Status st = whitted::applyKnob(s, k.flag, text, &known);
      bool inside = v >= k.range.lo && v <= k.range.hi;
      EXPECT_EQ(st.ok(), inside) << k.flag << " " << text;
      if (!st.ok()) {
        EXPECT_NE(st.error().message.find(k.flag), std::string::npos) << st.error().message;
      }
    }
  }
  bool known = true;
  whitted::RenderSettings s;
  EXPECT_FALSE(whitted::applyKnob(s, "--bogus", "1", &known).ok());
  EXPECT_FALSE(known);
}

TEST(Parse, IntegersNumbersAndChoices) {
  EXPECT_EQ(whitted::parseInteger("--n", "42", 0, 100).value(), 42);
  EXPECT_FALSE(whitted::parseInteger("--n", "4x", 0, 100).ok());
  EXPECT_FALSE(whitted::parseInteger("--n", "", 0, 100).ok());
  EXPECT_EQ(whitted::parseInteger("--n", "101", 0, 100).error().message, "--n: 101 is out of range [0, 100]");
  EXPECT_DOUBLE_EQ(whitted::parseNumber("--x", "0.5", 0, 1).value(), 0.5);
  EXPECT_FALSE(whitted::parseNumber("--x", "0", 0, 1, true).ok());
  EXPECT_FALSE(whitted::parseNumber("--x", "nan", 0, 1).ok());
  EXPECT_FALSE(whitted::parseNumber("--x", "inf", 0, 1e300).ok());
  EXPECT_EQ(whitted::parseNumber("--x", "180", 0, 180, true, true).error().message,
            "--x: 180 is out of range (0, 180)");
  EXPECT_EQ(whitted::parseChoice("--c", "soft", "hard|soft|area").value(), 1);
  EXPECT_EQ(whitted::parseChoice("--c", "x", "hard|soft|area").error().message,
            "--c: expected hard, soft or area, got 'x'");
  EXPECT_EQ(whitted::rangeText(1, 4096, true), "1-4096");
}

}  // namespace
