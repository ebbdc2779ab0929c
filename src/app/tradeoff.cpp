// `whitted tradeoff`: the speed/accuracy trade of every quality knob (issue 6).
//
// Knob sweep: for each scene a reference image is rendered with every knob at its accurate end
// (referenceSettings, sample counts adjustable with --ref-*), cached in HDR keyed by a hash of
// the scene file's bytes, the camera, the settings and the render kernel's SPIR-V. Then each
// sweep point is rendered (warm-up runs, then --runs timed runs; the time is the median of the
// GPU timestamps around the dispatches) and compared with the reference: RMSE and PSNR on linear
// HDR, SSIM on the tone-mapped image. A second reference with another seed measures the noise
// left in the reference itself. Output per scene: STEM.csv, STEM.json and STEM_reference.png.
//
// BVH sweep (--bvh): builder bins x leaf sizes; for each, the build time (median of
// --build-runs builds), the SAH cost and the trace time of a primary + shadow render; a static
// frame costs the trace, a frame that rebuilds the tree costs build + upload + trace. Output:
// bvh_STEM.csv and bvh_STEM.json.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "render/gpu_scene.h"
#include "render/renderer.h"
#include "util/cancel.h"
#include "util/parse.h"
#include "vk/spirv.h"

namespace whitted::app {

namespace {

namespace fs = std::filesystem;

double median(std::vector<double> v) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string jsonStr(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (static_cast<unsigned char>(c) < 0x20) o += ' ';
    else o += c;
  }
  return o + "\"";
}

// A number for JSON: non-finite values (PSNR of identical images) become null.
std::string jsonNum(double v, int precision = 6) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::string csvNum(double v, int precision = 6) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

Status writeText(const std::string& path, const std::string& text) {
  return writeFileAtomic(path, std::vector<uint8_t>(text.begin(), text.end()));
}

Result<std::string> readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Error{path + ": cannot read"};
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// FNV-1a, 64 bit: the cache key. Not cryptographic; a collision only serves a stale image.
struct Hasher {
  uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
  void str(const std::string& s) {
    value(s.size());
    bytes(s.data(), s.size());
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

std::string referenceKey(const std::string& sceneBytes, const Camera& cam, const RenderSettings& s) {
  Hasher k;
  k.str("whitted-tradeoff-reference-v2");
  k.str(sceneBytes);
  for (const glm::vec3& v : {cam.from, cam.at, cam.up}) k.value(v.x), k.value(v.y), k.value(v.z);
  k.value(cam.fovY);
  k.value(s.width), k.value(s.height), k.value(s.spp), k.value(s.maxDepth), k.value(s.minWeight);
  k.value(static_cast<uint32_t>(s.shadows)), k.value(s.lightSamples);
  k.value(static_cast<uint32_t>(s.ambient)), k.value(s.ambientSamples);
  k.value(s.metalSchlick), k.value(s.polishedNl), k.value(s.glassHighlightShadowed), k.value(s.seed);
  // The scene knobs change the scene itself (the file's bytes alone do not say it).
  if (std::string d = describe(s.scene); !d.empty()) k.str(d);
  // The kernel itself: a changed shader must not be compared with an image of the old one.
  if (const vk::SpirvModule* m = vk::findSpirv("render")) k.bytes(m->words, m->wordCount * 4);
  return k.hex();
}

std::string defaultCacheDir() {
  if (const char* d = std::getenv("WHITTED_CACHE"); d && *d) return std::string(d) + "/tradeoff";
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return std::string(d) + "/whitted/tradeoff";
  if (const char* d = std::getenv("HOME"); d && *d) return std::string(d) + "/.cache/whitted/tradeoff";
  return ".whitted-cache/tradeoff";
}

std::string stemOf(const std::string& path) { return fs::path(path).stem().string(); }

// ---- The sweep points.

struct Point {
  std::string name;   // label on the plot
  std::string group;  // which knob it varies
  RenderSettings s;
};

std::vector<Point> sweepPoints(const RenderSettings& base) {
  std::vector<Point> pts;
  auto add = [&](const std::string& name, const std::string& group, auto&& edit) {
    RenderSettings s = base;
    edit(s);
    pts.push_back({name, group, s});
  };
  add("paper default", "default", [](RenderSettings&) {});
  for (int n : {2, 4, 8, 16}) add("spp " + std::to_string(n), "spp", [n](RenderSettings& s) { s.spp = n; });
  add("hard shadows", "shadows", [](RenderSettings& s) { s.shadows = ShadowMode::Hard; });
  for (int n : {1, 4, 16, 64})
    add("area x" + std::to_string(n), "shadows", [n](RenderSettings& s) {
      s.shadows = ShadowMode::Area;
      s.lightSamples = n;
    });
  add("ambient constant", "ambient", [](RenderSettings& s) { s.ambient = AmbientMode::Constant; });
  add("ambient exact", "ambient", [](RenderSettings& s) { s.ambient = AmbientMode::Exact; });
  for (int n : {4, 16, 64})
    add("traced x" + std::to_string(n), "ambient", [n](RenderSettings& s) {
      s.ambient = AmbientMode::Traced;
      s.ambientSamples = n;
    });
  for (int d : {1, 2, 4, 16})
    add("depth " + std::to_string(d), "depth", [d](RenderSettings& s) { s.maxDepth = d; });
  for (float w : {0.0f, 0.1f, 0.3f}) {
    std::ostringstream n;
    n << "min-weight " << w;
    add(n.str(), "min-weight", [w](RenderSettings& s) { s.minWeight = w; });
  }
  add("specialize off", "specialize", [](RenderSettings& s) { s.specialize = false; });
  add("metal schlick", "metal", [](RenderSettings& s) { s.metalSchlick = true; });
  // Combinations: the classic Whitted cheap end, and steps towards the reference.
  add("cheap: hard+constant", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Hard;
    s.ambient = AmbientMode::Constant;
  });
  add("cheap spp 4", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Hard;
    s.ambient = AmbientMode::Constant;
    s.spp = 4;
  });
  add("soft+exact spp 4", "combo", [](RenderSettings& s) {
    s.ambient = AmbientMode::Exact;
    s.spp = 4;
  });
  add("area x4+traced x4 spp 4", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Area;
    s.lightSamples = 4;
    s.ambient = AmbientMode::Traced;
    s.ambientSamples = 4;
    s.spp = 4;
  });
  add("area x16+traced x16 spp 4", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Area;
    s.lightSamples = 16;
    s.ambient = AmbientMode::Traced;
    s.ambientSamples = 16;
    s.spp = 4;
  });
  add("area x4+traced x4 spp 16", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Area;
    s.lightSamples = 4;
    s.ambient = AmbientMode::Traced;
    s.ambientSamples = 4;
    s.spp = 16;
  });
  return pts;
}

// ---- A scene on the device, compiled once per material variant (metal schlick changes the
// material table) or per BVH setting.

struct Loaded {
  CompiledScene compiled;
  GpuScene gpu;
  std::unique_ptr<Renderer> renderer;
};

Result<std::unique_ptr<Loaded>> compileAndUpload(vk::Context& ctx, const Scene& scene,
                                                 const RenderSettings& s) {
  auto compiled = compileScene(scene, s);
  if (!compiled) return compiled.error();
  auto l = std::make_unique<Loaded>();
  l->compiled = std::move(compiled.value());
  auto g = uploadScene(ctx, l->compiled);
  if (!g) return g.error();
  l->gpu = std::move(g.value());
  l->renderer = std::make_unique<Renderer>(ctx, l->compiled, l->gpu);
  return l;
}

// Every sample starts with exactly one camera ray: a primary-ray count below width * height *
// spp means samples were lost on the device (their zero radiance still counted in the average).
uint64_t expectedPrimary(const RenderSettings& s) { return uint64_t(s.width) * s.height * s.spp; }

struct Timed {
  RenderOutput last;
  double gpuMs = -1, gpuMin = -1, gpuMax = -1, wallMs = -1;
};

// Warm-up renders (pipeline compilation, caches), then `runs` timed renders; the images are
// identical (fixed seed), the last one is kept.
Result<Timed> timedRender(Renderer& r, const Camera& cam, const RenderSettings& s, int warmup, int runs) {
  for (int i = 0; i < warmup; ++i) {
    auto o = r.render(cam, s, false);
    if (!o) return o.error();
  }
  Timed t;
  std::vector<double> gpu, wall;
  for (int i = 0; i < std::max(1, runs); ++i) {
    auto o = r.render(cam, s, false);
    if (!o) return o.error();
    gpu.push_back(o->gpuMs > 0 ? o->gpuMs : o->wallMs);
    wall.push_back(o->wallMs);
    t.last = std::move(o.value());
  }
  t.gpuMs = median(gpu);
  t.gpuMin = *std::min_element(gpu.begin(), gpu.end());
  t.gpuMax = *std::max_element(gpu.begin(), gpu.end());
  t.wallMs = median(wall);
  return t;
}

struct CachedImage {
  Image image;
  bool fromCache = false;
  double renderMs = -1;  // when rendered now
  std::string path;
};

// The image of `s`, from the cache when there, else rendered and stored.
Result<CachedImage> cachedRender(Renderer& r, const std::string& cacheDir, const std::string& sceneBytes,
                                 const Camera& cam, const RenderSettings& s, const std::string& what) {
  CachedImage c;
  c.path = cacheDir + "/" + referenceKey(sceneBytes, cam, s) + ".pfm";
  if (fs::exists(c.path)) {
    auto img = readPfm(c.path);
    if (img && img->width == s.width && img->height == s.height && img->channels == 3) {
      c.image = std::move(img.value());
      c.fromCache = true;
      std::fprintf(stderr, "whitted: tradeoff: %s from the cache (%s)\n", what.c_str(), c.path.c_str());
      return c;
    }
  }
  std::fprintf(stderr, "whitted: tradeoff: rendering %s (%s, seed %u) ...\n", what.c_str(),
               describe(s).c_str(), s.seed);
  auto o = r.render(cam, s, false);
  if (!o) return o.error();
  if (o->rays.primary != expectedPrimary(s))
    return Error{what + ": " + std::to_string(o->rays.primary) + " camera rays of " +
                 std::to_string(expectedPrimary(s)) + " were traced: samples were lost on the device"};
  c.image = std::move(o->color);
  c.renderMs = o->gpuMs > 0 ? o->gpuMs : o->wallMs;
  glm::ivec2 bad = findNonFinite(c.image);
  if (bad.x >= 0)
    return Error{what + ": non-finite value at pixel (" + std::to_string(bad.x) + ", " +
                 std::to_string(bad.y) + ")"};
  std::error_code ec;
  fs::create_directories(cacheDir, ec);
  Status st = writePfm(c.path, c.image);
  if (!st)
    std::fprintf(stderr, "whitted: tradeoff: cannot cache %s: %s\n", what.c_str(),
                 st.error().message.c_str());
  std::fprintf(stderr, "whitted: tradeoff: %s took %.0f ms\n", what.c_str(), c.renderMs);
  return c;
}

struct Options {
  std::vector<std::string> scenes;
  std::string out = "tradeoff-out";
  std::string cache;
  int runs = 3, warmup = 1, buildRuns = 3;
  int refSpp = -1, refLight = -1, refAmbient = -1, refDepth = -1;
  float refMinWeight = -1.0f;
  int refSeed = 1000;
  bool refCheck = true, bvh = false, images = false;
  std::string only;
  std::vector<int> bins = {4, 8, 16, 32, 64}, leaves = {1, 2, 4, 8, 16};
};

std::string settingsJson(const RenderSettings& s) {
  std::ostringstream o;
  o << "{\"spp\": " << s.spp << ", \"shadows\": \"" << toString(s.shadows)
    << "\", \"light_samples\": " << s.lightSamples << ", \"ambient\": \"" << toString(s.ambient)
    << "\", \"ambient_samples\": " << s.ambientSamples << ", \"max_depth\": " << s.maxDepth
    << ", \"min_weight\": " << jsonNum(s.minWeight)
    << ", \"specialize\": " << (s.specialize ? "true" : "false") << ", \"metal\": \""
    << (s.metalSchlick ? "schlick" : "paper") << "\", \"seed\": " << s.seed << "}";
  return o.str();
}

// ---- The knob sweep of one scene.

int sweepScene(vk::Context& ctx, const Options& opt, const RenderSettings& userBase,
               const std::string& path) {
  auto bytes = readBytes(path);
  if (!bytes) return std::fprintf(stderr, "whitted: %s\n", bytes.error().message.c_str()), 1;
  auto scene = loadSceneFor(path, userBase);
  if (!scene) return std::fprintf(stderr, "whitted: %s\n", scene.error().message.c_str()), 1;
  RenderSettings base = userBase;
  glm::ivec2 size = resolveSize(*scene, base);
  base.width = size.x, base.height = size.y;

  std::map<bool, std::unique_ptr<Loaded>> variants;  // by metalSchlick
  auto variant = [&](const RenderSettings& s) -> Result<Loaded*> {
    auto it = variants.find(s.metalSchlick);
    if (it != variants.end()) return it->second.get();
    auto l = compileAndUpload(ctx, *scene, s);
    if (!l) return l.error();
    Loaded* p = l->get();
    variants.emplace(s.metalSchlick, std::move(l.value()));
    return p;
  };
  auto first = variant(base);
  if (!first)
    return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), first.error().message.c_str()), 1;
  auto cam = resolveCamera(*scene, (*first)->compiled, base);
  if (!cam) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), cam.error().message.c_str()), 1;

  RenderSettings ref = referenceSettings(base);
  if (opt.refSpp > 0) ref.spp = opt.refSpp;
  if (opt.refLight > 0) ref.lightSamples = opt.refLight;
  if (opt.refAmbient > 0) ref.ambientSamples = opt.refAmbient;
  if (opt.refDepth >= 0) ref.maxDepth = opt.refDepth;
  if (opt.refMinWeight >= 0.0f) ref.minWeight = opt.refMinWeight;
  ref.seed = static_cast<uint32_t>(opt.refSeed);
  ref.specialize = true;

  const std::string cacheDir = opt.cache.empty() ? defaultCacheDir() : opt.cache;
  auto refImg = cachedRender(*(*first)->renderer, cacheDir, *bytes, *cam, ref, stemOf(path) + " reference");
  if (!refImg)
    return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), refImg.error().message.c_str()), 1;
  const Image& R = refImg->image;

  // Convergence of the reference: the same settings with another seed.
  ImageError check{};
  double checkSsim = -1;
  if (opt.refCheck) {
    RenderSettings ref2 = ref;
    ref2.seed = ref.seed + 1;
    auto img2 =
        cachedRender(*(*first)->renderer, cacheDir, *bytes, *cam, ref2, stemOf(path) + " reference (seed 2)");
    if (!img2)
      return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), img2.error().message.c_str()), 1;
    check = compareImages(R, img2->image);
    checkSsim = ssim(R, img2->image);
  }

  std::error_code ec;
  fs::create_directories(opt.out, ec);
  const std::string stem = stemOf(path);
  Status pngSt = writePng(opt.out + "/" + stem + "_reference.png", R);
  if (!pngSt) return std::fprintf(stderr, "whitted: %s\n", pngSt.error().message.c_str()), 1;

  struct Row {
    Point p;
    Timed t;
    ImageError e;
    double ssim = 0;
    bool pareto = false;
    uint64_t lost = 0;  // camera rays missing from width * height * spp
  };
  std::vector<Row> rows;
  for (const Point& p : sweepPoints(base)) {
    if (!opt.only.empty() && p.name.find(opt.only) == std::string::npos && p.group != opt.only &&
        p.group != "default")
      continue;
    if (cancelRequested()) return 130;
    auto l = variant(p.s);
    if (!l) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), l.error().message.c_str()), 1;
    auto t = timedRender(*(*l)->renderer, *cam, p.s, opt.warmup, opt.runs);
    if (!t)
      return std::fprintf(stderr, "whitted: %s: %s: %s\n", path.c_str(), p.name.c_str(),
                          t.error().message.c_str()),
             1;
    Row r{p, std::move(t.value()), {}, 0, false, 0};
    r.e = compareImages(r.t.last.color, R);
    r.ssim = ssim(r.t.last.color, R);
    r.lost = expectedPrimary(p.s) - std::min(expectedPrimary(p.s), r.t.last.rays.primary);
    std::fprintf(stderr, "whitted: tradeoff: %-12s %-28s %9.2f ms  rmse %.5f  psnr %6.2f  ssim %.4f%s\n",
                 stem.c_str(), p.name.c_str(), r.t.gpuMs, r.e.rmse, r.e.psnr, r.ssim,
                 r.lost ? "  (LOST SAMPLES)" : "");
    if (opt.images) {
      std::string name = p.name;
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      (void)writePng(opt.out + "/" + stem + "_" + name + ".png", r.t.last.color);
    }
    r.t.last.depth = Image();
    r.t.last.normal = Image();
    r.t.last.color = Image();
    rows.push_back(std::move(r));
  }
  // Kernel specialisation, A/B interleaved (on, off, on, off, ...) so that a change in the
  // machine's load hits both alike; the ratio of the medians is what specialisation buys.
  double abOn = -1, abOff = -1;
  int abPairs = 0;
  if (opt.only.empty() || opt.only == "specialize") {
    RenderSettings on = base, off = base;
    off.specialize = false;
    auto l = variant(base);
    if (!l) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), l.error().message.c_str()), 1;
    std::vector<double> tOn, tOff;
    abPairs = std::max(5, 2 * opt.runs);
    for (int i = 0; i < abPairs; ++i)
      for (const RenderSettings* s : {&on, &off}) {
        auto t = timedRender(*(*l)->renderer, *cam, *s, i == 0 ? opt.warmup : 0, 1);
        if (!t) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), t.error().message.c_str()), 1;
        (s == &on ? tOn : tOff).push_back(t->gpuMs);
      }
    abOn = median(tOn), abOff = median(tOff);
    std::fprintf(stderr,
                 "whitted: tradeoff: %-12s specialize A/B (%d pairs): on %.2f ms, off %.2f ms, off/on %.3f\n",
                 stem.c_str(), abPairs, abOn, abOff, abOff / abOn);
  }
  // Pareto front: no other point is at least as fast and at least as accurate, and better in one.
  for (Row& a : rows) {
    a.pareto = true;
    for (const Row& b : rows)
      if (&a != &b && b.t.gpuMs <= a.t.gpuMs && b.e.rmse <= a.e.rmse &&
          (b.t.gpuMs < a.t.gpuMs || b.e.rmse < a.e.rmse)) {
        a.pareto = false;
        break;
      }
  }

  std::ostringstream csv;
  csv << "name,group,spp,shadows,light_samples,ambient,ambient_samples,max_depth,min_weight,specialize,metal,"
         "gpu_ms,gpu_ms_min,gpu_ms_max,wall_ms,rays,rmse,psnr,ssim,max_abs,pareto,lost_samples\n";
  for (const Row& r : rows) {
    const RenderSettings& s = r.p.s;
    csv << '"' << r.p.name << "\"," << r.p.group << ',' << s.spp << ',' << toString(s.shadows) << ','
        << s.lightSamples << ',' << toString(s.ambient) << ',' << s.ambientSamples << ',' << s.maxDepth << ','
        << csvNum(s.minWeight) << ',' << (s.specialize ? "on" : "off") << ','
        << (s.metalSchlick ? "schlick" : "paper") << ',' << csvNum(r.t.gpuMs) << ',' << csvNum(r.t.gpuMin)
        << ',' << csvNum(r.t.gpuMax) << ',' << csvNum(r.t.wallMs) << ',' << r.t.last.rays.total() << ','
        << csvNum(r.e.rmse) << ',' << csvNum(r.e.psnr) << ',' << csvNum(r.ssim) << ',' << csvNum(r.e.maxAbs)
        << ',' << (r.pareto ? 1 : 0) << ',' << r.lost << '\n';
  }
  std::ostringstream js;
  js << "{\n  \"scene\": " << jsonStr(path) << ",\n  \"stem\": " << jsonStr(stem)
     << ",\n  \"device\": " << jsonStr(ctx.deviceName()) << ",\n  \"width\": " << base.width
     << ", \"height\": " << base.height << ", \"runs\": " << opt.runs << ", \"warmup\": " << opt.warmup
     << ",\n  \"time\": \"median of the GPU timestamps around all dispatches of a render, ms\""
     << ",\n  \"reference\": {\"settings\": " << settingsJson(ref)
     << ", \"describe\": " << jsonStr(describe(ref)) << ", \"cache\": " << jsonStr(refImg->path)
     << ", \"from_cache\": " << (refImg->fromCache ? "true" : "false")
     << ", \"render_ms\": " << jsonNum(refImg->renderMs);
  if (opt.refCheck)
    js << ",\n    \"seed_check\": {\"rmse\": " << jsonNum(check.rmse) << ", \"psnr\": " << jsonNum(check.psnr)
       << ", \"ssim\": " << jsonNum(checkSsim) << ", \"noise_rmse\": " << jsonNum(check.rmse / std::sqrt(2.0))
       << ", \"note\": \"rmse between two seeds of the reference; one reference's own noise is "
          "rmse/sqrt(2)\"}";
  js << "},\n  \"specialize_ab\": {\"pairs\": " << abPairs << ", \"on_ms\": " << jsonNum(abOn)
     << ", \"off_ms\": " << jsonNum(abOff) << ", \"off_over_on\": " << jsonNum(abOn > 0 ? abOff / abOn : -1.0)
     << ", \"features\": " << (*first)->compiled.features << "}";
  js << ",\n  \"points\": [\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    js << "    {\"name\": " << jsonStr(r.p.name) << ", \"group\": " << jsonStr(r.p.group)
       << ", \"settings\": " << settingsJson(r.p.s) << ", \"gpu_ms\": " << jsonNum(r.t.gpuMs)
       << ", \"gpu_ms_min\": " << jsonNum(r.t.gpuMin) << ", \"gpu_ms_max\": " << jsonNum(r.t.gpuMax)
       << ", \"wall_ms\": " << jsonNum(r.t.wallMs) << ", \"rays\": " << r.t.last.rays.total()
       << ", \"rmse\": " << jsonNum(r.e.rmse) << ", \"psnr\": " << jsonNum(r.e.psnr)
       << ", \"ssim\": " << jsonNum(r.ssim) << ", \"max_abs\": " << jsonNum(r.e.maxAbs)
       << ", \"pareto\": " << (r.pareto ? "true" : "false") << ", \"lost_samples\": " << r.lost << "}"
       << (i + 1 < rows.size() ? "," : "") << "\n";
  }
  js << "  ]\n}\n";
  for (auto [file, text] : {std::pair{opt.out + "/" + stem + ".csv", csv.str()},
                            std::pair{opt.out + "/" + stem + ".json", js.str()}}) {
    Status st = writeText(file, text);
    if (!st) return std::fprintf(stderr, "whitted: %s\n", st.error().message.c_str()), 1;
  }
  std::fprintf(stderr, "whitted: tradeoff: %s: wrote %s/%s.{csv,json}; reference noise rmse %.5f\n",
               stem.c_str(), opt.out.c_str(), stem.c_str(), check.rmse / std::sqrt(2.0));
  return 0;
}

// ---- The BVH sweep of one scene.

int bvhScene(vk::Context& ctx, const Options& opt, const RenderSettings& userBase, const std::string& path) {
  auto scene = loadSceneFor(path, userBase);
  if (!scene) return std::fprintf(stderr, "whitted: %s\n", scene.error().message.c_str()), 1;
  RenderSettings s = userBase;
  glm::ivec2 size = resolveSize(*scene, s);
  s.width = size.x, s.height = size.y;
  // A primary + shadow render: camera rays and one hard shadow ray per light, no secondary rays.
  s.spp = 1;
  s.maxDepth = 0;
  s.shadows = ShadowMode::Hard;
  s.ambient = AmbientMode::Constant;

  struct Row {
    int bins, leaf;
    double buildMs, uploadMs, traceMs, traceMin, traceMax, sah;
    uint32_t nodes, depth;
    uint64_t rays;
    double rmseVsFirst;
  };
  std::vector<Row> rows;
  Image firstImage;
  Camera cam;
  const std::string stem = stemOf(path);
  for (int bins : opt.bins)
    for (int leaf : opt.leaves) {
      if (cancelRequested()) return 130;
      RenderSettings b = s;
      b.bvhBins = bins;
      b.bvhLeafSize = leaf;
      std::vector<double> builds;
      for (int i = 0; i < std::max(1, opt.buildRuns) - 1; ++i) {
        auto c = compileScene(*scene, b);
        if (!c) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), c.error().message.c_str()), 1;
        builds.push_back(c->buildMs);
      }
      auto l = compileAndUpload(ctx, *scene, b);
      if (!l) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), l.error().message.c_str()), 1;
      builds.push_back((*l)->compiled.buildMs);
      if (rows.empty()) {
        auto c = resolveCamera(*scene, (*l)->compiled, b);
        if (!c) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), c.error().message.c_str()), 1;
        cam = *c;
      }
      auto t = timedRender(*(*l)->renderer, cam, b, opt.warmup, opt.runs);
      if (!t) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), t.error().message.c_str()), 1;
      const bvh::BvhStats& st = (*l)->compiled.bvh.stats;
      Row r{bins,
            leaf,
            median(builds),
            (*l)->gpu.uploadMs,
            t->gpuMs,
            t->gpuMin,
            t->gpuMax,
            st.sahCost,
            static_cast<uint32_t>((*l)->compiled.bvh.nodes.size()),
            st.depth,
            t->last.rays.total(),
            0.0};
      if (rows.empty()) firstImage = t->last.color;
      r.rmseVsFirst = compareImages(t->last.color, firstImage).rmse;
      std::fprintf(
          stderr,
          "whitted: tradeoff: bvh %-12s bins %2d leaf %2d  build %8.2f ms  trace %8.2f ms  sah %8.2f  "
          "nodes %u\n",
          stem.c_str(), bins, leaf, r.buildMs, r.traceMs, r.sah, r.nodes);
      rows.push_back(r);
    }
  std::ostringstream csv, js;
  csv << "bins,leaf,build_ms,upload_ms,trace_ms,trace_ms_min,trace_ms_max,static_frame_ms,rebuild_frame_ms,"
         "sah_cost,nodes,depth,rays,mrays_per_s,rmse_vs_first\n";
  js << "{\n  \"scene\": " << jsonStr(path) << ",\n  \"stem\": " << jsonStr(stem)
     << ",\n  \"device\": " << jsonStr(ctx.deviceName()) << ",\n  \"width\": " << s.width
     << ", \"height\": " << s.height << ", \"runs\": " << opt.runs << ", \"build_runs\": " << opt.buildRuns
     << ", \"primitives\": " << (scene->triangleCount() + scene->spheres.size())
     << ",\n  \"render\": \"spp 1, primary + one hard shadow ray per light (max depth 0)\""
     << ",\n  \"rows\": [\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    double mrays = r.traceMs > 0 ? double(r.rays) / (r.traceMs * 1e3) : 0.0;
    double rebuild = r.buildMs + r.uploadMs + r.traceMs;
    csv << r.bins << ',' << r.leaf << ',' << csvNum(r.buildMs) << ',' << csvNum(r.uploadMs) << ','
        << csvNum(r.traceMs) << ',' << csvNum(r.traceMin) << ',' << csvNum(r.traceMax) << ','
        << csvNum(r.traceMs) << ',' << csvNum(rebuild) << ',' << csvNum(r.sah) << ',' << r.nodes << ','
        << r.depth << ',' << r.rays << ',' << csvNum(mrays) << ',' << csvNum(r.rmseVsFirst) << '\n';
    js << "    {\"bins\": " << r.bins << ", \"leaf\": " << r.leaf << ", \"build_ms\": " << jsonNum(r.buildMs)
       << ", \"upload_ms\": " << jsonNum(r.uploadMs) << ", \"trace_ms\": " << jsonNum(r.traceMs)
       << ", \"trace_ms_min\": " << jsonNum(r.traceMin) << ", \"trace_ms_max\": " << jsonNum(r.traceMax)
       << ", \"static_frame_ms\": " << jsonNum(r.traceMs) << ", \"rebuild_frame_ms\": " << jsonNum(rebuild)
       << ", \"sah_cost\": " << jsonNum(r.sah) << ", \"nodes\": " << r.nodes << ", \"depth\": " << r.depth
       << ", \"rays\": " << r.rays << ", \"mrays_per_s\": " << jsonNum(mrays)
       << ", \"rmse_vs_first\": " << jsonNum(r.rmseVsFirst) << "}" << (i + 1 < rows.size() ? "," : "")
       << "\n";
  }
  js << "  ]\n}\n";
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  for (auto [file, text] : {std::pair{opt.out + "/bvh_" + stem + ".csv", csv.str()},
                            std::pair{opt.out + "/bvh_" + stem + ".json", js.str()}}) {
    Status st = writeText(file, text);
    if (!st) return std::fprintf(stderr, "whitted: %s\n", st.error().message.c_str()), 1;
  }
  std::fprintf(stderr, "whitted: tradeoff: wrote %s/bvh_%s.{csv,json}\n", opt.out.c_str(), stem.c_str());
  return 0;
}

// --bins / --leaves: a comma-separated list of integers in [lo, hi].
Status parseList(const std::string& flag, const std::string& v, int lo, int hi, std::vector<int>& dst) {
  std::vector<int> out;
  std::stringstream ss(v);
  std::string part;
  while (std::getline(ss, part, ',')) {
    auto x = parseInteger(flag, part, lo, hi);
    if (!x) return Error{x.error().message + " (in the list '" + v + "')"};
    out.push_back(static_cast<int>(*x));
  }
  if (out.empty()) return Error{flag + ": empty list"};
  dst = out;
  return okStatus();
}

std::string listText(const std::vector<int>& v) {
  std::string s;
  for (int x : v) {  // not `"," + std::to_string(x)`: GCC 12's -Wrestrict false positive (PR 105329)
    if (!s.empty()) s += ',';
    s += std::to_string(x);
  }
  return s;
}

struct TradeoffArgs {
  Options opt;
  CommonOptions o;
};

int tradeoff(TradeoffArgs& args) {
  const Options& opt = args.opt;
  CommonOptions& o = args.o;
  if (o.settings.width == 0 && o.settings.height == 0) o.settings.width = 160, o.settings.height = 120;

  auto ctx = vk::createContext(o.context);
  if (!ctx) {
    std::fprintf(stderr, "whitted: %s\n", ctx.error().message.c_str());
    return 1;
  }
  std::fprintf(stderr, "whitted: tradeoff on %s\n", (*ctx)->deviceName().c_str());
  for (const std::string& scene : opt.scenes) {
    int r = opt.bvh ? bvhScene(**ctx, opt, o.settings, scene) : sweepScene(**ctx, opt, o.settings, scene);
    if (r) return r;
  }
  if ((*ctx)->validationEnabled && (*ctx)->validationMessages.load() > 0) {
    std::fprintf(stderr, "whitted: the validation layer reported %u message(s)\n",
                 (*ctx)->validationMessages.load());
    return 1;
  }
  return 0;
}

}  // namespace

void addTradeoffCommand(CLI::App& app, Run& run) {
  auto a = std::make_shared<TradeoffArgs>();
  a->o.settings.tileSize = 4096;  // one submission per render: the timestamps bracket the work only
  CLI::App* cmd = addCommand(app, "tradeoff", "speed against accuracy of every knob, against a reference",
                             run, [a] { return tradeoff(*a); });
  addSceneArgs(*cmd, a->opt.scenes);
  Options& opt = a->opt;
  const RenderSettings ref = referenceSettings(RenderSettings{});
  const char* group = "Sweep";
  addFile(*cmd, "--out", opt.out, "DIR", "output directory (default tradeoff-out)").group(group);
  addFile(*cmd, "--cache", opt.cache, "DIR",
          "reference cache (default $WHITTED_CACHE/tradeoff, else ~/.cache/whitted/tradeoff)")
      .group(group);
  addFile(*cmd, "--only", opt.only, "NAME",
          "only the sweep points whose name contains NAME, or of group NAME")
      .group(group);
  addInt(*cmd, "--runs", opt.runs, 1, 1000, "timed renders per point (the median is reported)").group(group);
  addInt(*cmd, "--warmup", opt.warmup, 0, 100, "untimed renders before them").group(group);
  addInt(*cmd, "--ref-spp", opt.refSpp, 1, 4096, "the reference's samples per pixel", std::to_string(ref.spp))
      .group(group);
  addInt(*cmd, "--ref-light-samples", opt.refLight, 1, 4096, "the reference's shadow rays per light",
         std::to_string(ref.lightSamples))
      .group(group);
  addInt(*cmd, "--ref-ambient-samples", opt.refAmbient, 1, 4096, "the reference's sky rays per hit",
         std::to_string(ref.ambientSamples))
      .group(group);
  addInt(*cmd, "--ref-max-depth", opt.refDepth, 0, 16, "the reference's ray-tree depth",
         std::to_string(ref.maxDepth))
      .group(group);
  addNumber(*cmd, "--ref-min-weight", opt.refMinWeight, 0.0, 1.0, "the reference's weight cutoff",
            numberText(ref.minWeight))
      .group(group);
  addInt(*cmd, "--ref-seed", opt.refSeed, 0, 1 << 30, "seed of the reference").group(group);
  addFlag(
      *cmd, "--no-ref-check", [&opt] { opt.refCheck = false; },
      "skip the second reference that measures the reference's own noise")
      .group(group);
  addFlag(*cmd, "--images", opt.images, "also write each point's image").group(group);
  const char* bvh = "BVH sweep";
  addFlag(*cmd, "--bvh", opt.bvh, "sweep the BVH builder's bins and leaf sizes instead of the knobs")
      .group(bvh);
  // The lists take the values of the knobs they sweep.
  for (auto [flag, knobFlag, list] :
       {std::tuple{"--bins", "--bvh-bins", &opt.bins}, std::tuple{"--leaves", "--bvh-leaf", &opt.leaves}}) {
    const KnobInfo& k = *std::find_if(knobTable().begin(), knobTable().end(),
                                      [&](const KnobInfo& i) { return std::string(i.flag) == knobFlag; });
    addParsed(
        *cmd, flag, "N,...",
        [flag, &k, list](const std::string& v) {
          return parseList(flag, v, static_cast<int>(k.range.lo), static_cast<int>(k.range.hi), *list);
        },
        std::string("values of ") + knobFlag + " to sweep, each " + knobRangeText(k) + " (default " +
            listText(*list) + ")")
        .group(bvh);
  }
  addInt(*cmd, "--build-runs", opt.buildRuns, 1, 100, "timed builds per point").group(bvh);
  addContextOptions(*cmd, a->o.context);
  addKnobs(*cmd, a->o.settings, kKnobAll);
  setFooter(*cmd, "Here --tile defaults to 4096 (one submission per render) and the size to 160x120.");
}

}  // namespace whitted::app
