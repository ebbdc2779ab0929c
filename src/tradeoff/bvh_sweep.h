// The trade-off study's BVH sweep (`whitted tradeoff --bvh`): builder bins x leaf sizes; for
// each, the build time (median of --build-runs builds), the SAH cost and the trace time of a
// primary + shadow render; a static frame costs the trace, a frame that rebuilds the tree costs
// build + upload + trace. Output: bvh_STEM.csv and bvh_STEM.json in opt.out.
#pragma once

#include <string>

#include "render/settings.h"
#include "tradeoff/sweep.h"
#include "vk/context.h"

namespace whitted::tradeoff {

// The exit code: 0, 1 on a failure (said on stderr), 130 when interrupted.
int bvhSweep(vk::Context& ctx, const TradeoffOptions& opt, const RenderSettings& userBase,
             const std::string& path);

}  // namespace whitted::tradeoff
