// The device check of `whitted selfcheck`: one call creates the selfcheck kernel
// (shaders/selfcheck.comp) and its buffer, runs it and reads back what it wrote.
#pragma once

#include "util/result.h"
#include "vk/context.h"

namespace whitted {

// Runs the selfcheck kernel over 4096 words on `ctx`'s device and checks every word it wrote
// (2i + 1 at i). Fails with a one-line reason: a pipeline or buffer that could not be created,
// or the first word the kernel got wrong.
Status runSelfcheck(vk::Context& ctx);

}  // namespace whitted
