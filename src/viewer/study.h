// The frameless study (`whitted view --frameless-study OUT.csv`), offscreen, no window: the
// camera orbits by 10 degrees at t = 0 after the image converged at the old position; then
// each mode renders frames for `studyMs` of measured device time, and after each frame the
// image a display would show is compared with a converged render of the new position (RMSE,
// linear). Full frames: the display keeps the old image until the first full frame of the new
// view is done, then accumulates 1 jittered spp per frame. Frameless: each frame updates N
// pixels of the Hilbert/chunk order (first visits replace, later ones blend with --blend), N
// adapted to --target-ms. Writes the per-frame rows to options.study and prints a summary.
#pragma once

#include <string>

#include "render/renderer.h"
#include "render/settings.h"
#include "util/result.h"
#include "viewer/camera_rig.h"
#include "viewer/viewer.h"
#include "vk/context.h"

namespace whitted::viewer {

Status runStudy(vk::Context& ctx, Renderer& renderer, const CameraRig& rig, RenderSettings s,
                const ViewOptions& o, const std::string& sceneName);

}  // namespace whitted::viewer
