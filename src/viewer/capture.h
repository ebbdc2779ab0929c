// Images the viewer takes: the accumulation buffer's average (the frameless study compares it
// with a reference), the texels of a presented frame as an image (screenshots), and the file
// name of a screenshot taken with P.
#pragma once

#include <cstdint>
#include <string>

#include "render/image.h"
#include "render/renderer.h"
#include "vk/context.h"

namespace whitted::viewer {

// The average of the accumulation buffer (rgb sum / sample count), as linear RGB.
Image averageOf(vk::Context& ctx, const RenderTarget& t);

// Packed 8-bit sRGB texels (as present.comp writes them) to a linear image for writePng, which
// encodes them back to the same bytes.
Image fromTexels(const uint32_t* texels, int width, int height, bool bgra);

// whitted-DATE-TIME.png, local time.
std::string screenshotName();

}  // namespace whitted::viewer
