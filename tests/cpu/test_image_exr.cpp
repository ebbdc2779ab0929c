// writeExr: every layer's channels come back bit for bit through OpenEXR's own reader (row 0
// at the top, +inf and signed values kept), mismatched layers are refused, and a failed write
// names the file and leaves nothing behind.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>

#include "render/image.h"

namespace {

namespace fs = std::filesystem;
using whitted::ExrLayer;
using whitted::Image;

fs::path scratchDir() {
  fs::path dir = fs::temp_directory_path() / ("whitted-exr-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

// One channel of an EXR file as floats, row 0 at the top.
std::vector<float> readChannel(const std::string& path, const char* name, int& width, int& height) {
  Imf::InputFile file(path.c_str());
  const Imath::Box2i window = file.header().dataWindow();
  width = window.max.x - window.min.x + 1;
  height = window.max.y - window.min.y + 1;
  std::vector<float> values(size_t(width) * height, -1.0f);
  Imf::FrameBuffer frame;
  frame.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(values.data()), sizeof(float),
                                sizeof(float) * size_t(width)));
  file.setFrameBuffer(frame);
  file.readPixels(window.min.y, window.max.y);
  return values;
}

bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0; }

TEST(ImageExr, LayersRoundTripBitForBit) {
  const int w = 7, h = 5;
  Image color(w, h, 3), depth(w, h, 1), normal(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        color.at(x, y)[c] = 0.1f * float(x) + 0.01f * float(y) + 1e-3f * float(c) + 1e-7f;
        normal.at(x, y)[c] = c == 1 ? -0.5f - 0.01f * float(x) : 0.25f * float(y - c);
      }
      depth.at(x, y)[0] = x == 3 && y == 2 ? std::numeric_limits<float>::infinity() : 1.5f + float(x * h + y);
    }
  const fs::path dir = scratchDir();
  const std::string path = (dir / "out.exr").string();
  ASSERT_TRUE(whitted::writeExr(path, {{&color, {"R", "G", "B"}},
                                       {&depth, {"depth.Z"}},
                                       {&normal, {"normal.X", "normal.Y", "normal.Z"}}})
                  .ok());
  Imf::InputFile file(path.c_str());
  std::vector<std::string> names;
  for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
    names.emplace_back(it.name());
    EXPECT_EQ(it.channel().type, Imf::FLOAT) << it.name();
  }
  EXPECT_EQ(names, (std::vector<std::string>{"B", "G", "R", "depth.Z", "normal.X", "normal.Y", "normal.Z"}));

  struct Expect {
    const char* name;
    const Image& image;
    int channel;
  };
  for (const Expect& e :
       {Expect{"R", color, 0}, Expect{"G", color, 1}, Expect{"B", color, 2}, Expect{"depth.Z", depth, 0},
        Expect{"normal.X", normal, 0}, Expect{"normal.Y", normal, 1}, Expect{"normal.Z", normal, 2}}) {
    int rw = 0, rh = 0;
    std::vector<float> got = readChannel(path, e.name, rw, rh);
    ASSERT_EQ(rw, w);
    ASSERT_EQ(rh, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        EXPECT_TRUE(sameBits(got[size_t(y) * w + x], e.image.at(x, y)[e.channel]))
            << e.name << " at (" << x << ", " << y << "): " << got[size_t(y) * w + x]
            << " != " << e.image.at(x, y)[e.channel];
  }
  fs::remove_all(dir);
}

TEST(ImageExr, RefusesLayersOfDifferentSizesOrChannelCounts) {
  Image a(4, 4, 3), b(4, 3, 1);
  EXPECT_FALSE(whitted::writeExr("/nonexistent/x.exr", {{&a, {"R", "G", "B"}}, {&b, {"depth.Z"}}}).ok());
  EXPECT_FALSE(whitted::writeExr("/nonexistent/x.exr", {{&a, {"R", "G"}}}).ok());
  EXPECT_FALSE(whitted::writeExr("/nonexistent/x.exr", {}).ok());
}

TEST(ImageExr, UnwritablePathNamesTheFileAndLeavesNothing) {
  const fs::path dir = scratchDir();
  const std::string path = (dir / "missing" / "x.exr").string();
  Image a(2, 2, 3);
  whitted::Status st = whitted::writeExr(path, {{&a, {"R", "G", "B"}}});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find(path), std::string::npos) << st.error().message;
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

}  // namespace
