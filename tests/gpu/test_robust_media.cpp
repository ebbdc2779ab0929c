// Robustness of angles and media (issue 7, docs/robustness.md): grazing incidence on polished
// and metal surfaces against closed forms, a dielectric of ior 1 that must vanish, a white
// furnace of glass (energy never created), total internal reflection in a prism and around an
// air bubble in a glass sphere at the critical angle, and Beer's law for kappa x from 0 to 1e4.
// Lines "ROBUST<TAB>case<TAB>status<TAB>measured<TAB>source" feed tools/robustness_report.sh.
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

#include "robust_util.h"

namespace {

using whitted::AmbientMode;
using whitted::Camera;
using whitted::compareImages;
using whitted::findNonFinite;
using whitted::Light;
using whitted::Material;
using whitted::MaterialClass;
using whitted::RenderSettings;
using whitted::Scene;
using whitted::ShadowMode;
using whitted::Sphere;
using whitted::test::primaryDir;
using whitted::test::renderScene;

using RobustMedia = whitted::test::GpuTest;
using RobustAngle = whitted::test::GpuTest;

const std::string kRoot = WHITTED_SOURCE_DIR;

using whitted::test::fmt;
using whitted::test::nonFiniteIn;
using whitted::test::report;

double schlick5(double c) { return std::pow(1.0 - std::clamp(c, 0.0, 1.0), 5.0); }

// ---- Grazing rays on a polished and a metal plane, no lights, constant ambient la, uniform
// background b: polished L = kd (1 - (1-c)^5) la + (R0 + (1-R0)(1-c)^5) b, metal L = ks b,
// with c = n.v down to 1e-4.
TEST_F(RobustAngle, GrazingPolishedAndMetalPlanesFollowTheirClosedForms) {
  for (MaterialClass cls : {MaterialClass::Polished, MaterialClass::Metal}) {
    Scene s;
    s.source = "grazing";
    Material m;
    m.cls = cls;
    m.kd = {0.6f, 0.3f, 0.2f};
    m.ks = {0.9f, 0.8f, 0.5f};
    m.r0 = 0.05f;
    s.materials.push_back(m);
    const float E = 1e4f;
    whitted::test::addQuad(s, {-E, 0, -E}, {-E, 0, E}, {E, 0, E}, {E, 0, -E}, 0);
    s.ambient.sky = s.ambient.ground = {0.4f, 0.5f, 0.6f};
    s.background = {0.9f, 0.7f, 0.5f};
    s.camera = Camera{{0.0f, 0.01f, 0.0f}, {0.0f, 0.01f - 0.02f, -1.0f}, {0, 1, 0}, 2.5f};
    s.hasCamera = true;
    s.width = 16;
    s.height = 48;
    RenderSettings rs;
    rs.ambient = AmbientMode::Constant;
    auto r = renderScene(s, rs, true);
    std::string nf = nonFiniteIn(r.out);
    EXPECT_EQ(nf, "");
    double worst = 0.0, minCos = 1.0;
    int checked = 0;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        glm::dvec3 o(r.camera.from), d = primaryDir(r.camera, s.width, s.height, x + 0.5, y + 0.5);
        if (d.y > -2e-6) continue;
        double t = -o.y / d.y;
        glm::dvec3 p = o + t * d;
        if (std::fabs(p.x) > 0.99 * E || std::fabs(p.z) > 0.99 * E) continue;
        double c = -d.y;
        minCos = std::fmin(minCos, c);
        for (int k = 0; k < 3; ++k) {
          double la = s.ambient.sky[k], b = s.background[k];
          double expect = cls == MaterialClass::Metal
                              ? m.ks[k] * b
                              : m.kd[k] * (1.0 - schlick5(c)) * la + (m.r0 + (1.0 - m.r0) * schlick5(c)) * b;
          double err = std::fabs(r.out.color.at(x, y)[k] - expect) / expect;
          worst = std::fmax(worst, err);
        }
        ++checked;
      }
    EXPECT_GT(checked, 200);
    bool ok = nf.empty() && worst < 1e-3;
    EXPECT_TRUE(ok) << "class " << int(cls) << " worst relative error " << worst;
    report(std::string("grazing ") + (cls == MaterialClass::Metal ? "metal" : "polished") +
               " plane vs closed form",
           ok ? "PASS" : "FAIL",
           fmt("max rel. error %.2g over %d px, n.v down to %.1e", worst, checked, minCos),
           "mirror ray re-mirrored about ng when ns tips it under (render.comp)");
  }
}

// ---- ior exactly 1: the glass sphere of the default scene disappears. No lights (so there is
// no highlight), absorption 0: the image equals the scene without the sphere.
TEST_F(RobustMedia, IorOneDielectricIsInvisible) {
  auto loaded = whitted::loadScene(kRoot + "/scenes/default.json");
  ASSERT_TRUE(loaded);
  Scene s = std::move(loaded.value());
  s.width = 64;
  s.height = 48;
  s.lights.clear();
  uint32_t glass = 0;
  for (uint32_t i = 0; i < s.materials.size(); ++i)
    if (s.materials[i].cls == MaterialClass::Dielectric) glass = i;
  s.materials[glass].ior = 1.0f;
  s.materials[glass].absorption = glm::vec3(0.0f);
  Scene without = s;
  std::erase_if(without.spheres, [&](const Sphere& sp) { return sp.material == glass; });
  ASSERT_LT(without.spheres.size(), s.spheres.size());
  RenderSettings rs;
  auto a = renderScene(s, rs, true);
  auto b = renderScene(without, rs, true);
  std::string nf = nonFiniteIn(a.out);
  auto e = compareImages(a.out.color, b.out.color);
  bool ok = nf.empty() && e.maxAbs <= 1e-4;
  EXPECT_TRUE(ok) << "max |diff| " << e.maxAbs << " " << nf;
  report("ior 1 sphere vanishes (default scene, no lights)", ok ? "PASS" : "FAIL",
         fmt("max |diff| %.3g, PSNR %.1f dB", e.maxAbs, e.psnr) + (nf.empty() ? "" : ", " + nf),
         "fresnelDielectric: ni == nt is no interface (ks 0, t = d)");
}

// ---- White furnace: glass (sphere and slab seen edge-on and at grazing angles) with no
// absorption in a uniform background with no lights. Every path ends in the background with
// weight ks or kt products summing to at most 1: L <= b everywhere (nothing is created), and
// L >= 0.9 b (pruning at minWeight 0.02 and the depth limit lose little).
TEST_F(RobustMedia, GlassFurnaceNeverCreatesEnergy) {
  Scene s;
  s.source = "furnace";
  Material glass;
  glass.cls = MaterialClass::Dielectric;
  glass.ior = 1.5f;
  s.materials.push_back(glass);
  s.spheres.push_back(Sphere{{-1.2f, 0.0f, 0.0f}, 1.0f, 0});
  whitted::test::addBox(s, {0.2f, -1.0f, -1.0f}, {2.2f, -0.8f, 1.0f}, 0);  // a thin slab
  whitted::test::addBox(s, {0.5f, -0.4f, -0.6f}, {1.7f, 0.8f, 0.6f}, 0);   // a block
  s.background = {0.8f, 0.8f, 0.8f};
  s.camera = Camera{{0.3f, -0.88f, 6.0f}, {0.3f, -0.2f, 0.0f}, {0, 1, 0}, 45.0f};  // eye at the slab's height
  s.hasCamera = true;
  s.width = 48;
  s.height = 36;
  RenderSettings rs;
  rs.maxDepth = 12;
  auto r = renderScene(s, rs, true);
  std::string nf = nonFiniteIn(r.out);
  double lo = 1e9, hi = 0.0;
  for (float v : r.out.color.pixels) lo = std::fmin(lo, v / 0.8), hi = std::fmax(hi, v / 0.8);
  bool ok = nf.empty() && hi <= 1.0 + 1e-5 && lo >= 0.85;
  EXPECT_TRUE(ok) << "L/b in [" << lo << ", " << hi << "] " << nf;
  report("glass furnace (sphere, slab edge-on, block): L/b", ok ? "PASS" : "FAIL",
         fmt("L/b in [%.4f, %.6f]", lo, hi) + (nf.empty() ? "" : ", " + nf),
         "kt = 1 - ks (Schlick, min-cosine rule); TIR gives ks = 1");
}

// ---- Total internal reflection in a right-angle prism: rays enter the front face, meet the
// 45-degree hypotenuse from inside; where n sin(theta) > 1 they are reflected down onto a red
// floor, elsewhere they leave through it to the green background. The boundary in the image
// follows the critical angle computed here.
TEST_F(RobustMedia, PrismTirFollowsTheCriticalAngle) {
  Scene s;
  s.source = "prism";
  Material glass;
  glass.cls = MaterialClass::Dielectric;
  glass.ior = 1.5f;
  Material red;
  red.kd = {1.0f, 0.0f, 0.0f};
  s.materials = {glass, red};
  // Triangle A(y 1, z 0), B(y -1, z 0), C(y -1, z -2) extruded along x in [-2, 2].
  whitted::Mesh m;
  const float X = 2.0f;
  m.positions = {{-X, 1, 0}, {-X, -1, 0}, {-X, -1, -2}, {X, 1, 0}, {X, -1, 0}, {X, -1, -2}};
  m.indices = {{0, 1, 2}, {3, 5, 4}, {0, 3, 4}, {0, 4, 1}, {1, 4, 5}, {1, 5, 2}, {0, 2, 5}, {0, 5, 3}};
  m.material = 0;
  s.meshes.push_back(m);
  // The red floor only under the bottom face: rays leaving the hypotenuse near the critical angle
  // run down along it and pass behind the strip.
  whitted::test::addQuad(s, {-50, -1.5f, -2.3f}, {-50, -1.5f, 0.3f}, {50, -1.5f, 0.3f}, {50, -1.5f, -2.3f},
                         1);
  s.ambient.sky = s.ambient.ground = {0.5f, 0.5f, 0.5f};
  s.background = {0.0f, 1.0f, 0.0f};
  s.camera = Camera{{0.0f, 0.0f, 5.0f}, {0.0f, 0.0f, 0.0f}, {0, 1, 0}, 40.0f};
  s.hasCamera = true;
  s.width = 48;
  s.height = 48;
  RenderSettings rs;
  rs.ambient = AmbientMode::Constant;
  auto r = renderScene(s, rs, true);
  std::string nf = nonFiniteIn(r.out);
  const double n = 1.5;
  const glm::dvec3 nh = glm::normalize(glm::dvec3(0, 1, -1));  // hypotenuse normal, outward
  int tir = 0, through = 0, wrong = 0;
  double tirGreenMax = 0.0, throughGreenMin = 1.0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      glm::dvec3 o(r.camera.from), d = primaryDir(r.camera, s.width, s.height, x + 0.5, y + 0.5);
      double t = -o.z / d.z;
      glm::dvec3 p = o + t * d;
      if (std::fabs(p.x) > 1.5 || std::fabs(p.y) > 0.9) continue;
      glm::dvec3 in = glm::refract(d, glm::dvec3(0, 0, 1), 1.0 / n);
      // The hypotenuse plane: points q with (q - A).nh = 0, A = (x, 1, 0).
      double th = glm::dot(glm::dvec3(0, 1, 0) - p, nh) / glm::dot(in, nh);
      glm::dvec3 q = p + th * in;
      if (!(th > 0) || q.y < -0.9 || std::fabs(q.x) > 1.8) continue;
      double cosI = std::fabs(glm::dot(in, nh));
      double nsin = n * std::sqrt(1.0 - cosI * cosI);
      float g = r.out.color.at(x, y)[1];
      if (nsin > 1.01) {
        ++tir;
        tirGreenMax = std::fmax(tirGreenMax, g);
        wrong += g > 0.2f;
      } else if (nsin < 0.95) {
        ++through;
        throughGreenMin = std::fmin(throughGreenMin, g);
        wrong += g < 0.5f;
      }
    }
  EXPECT_GT(tir, 50);
  EXPECT_GT(through, 30);
  bool ok = nf.empty() && wrong == 0;
  EXPECT_TRUE(ok) << wrong << " pixels on the wrong side of the critical angle " << nf;
  report("TIR in a 45-degree glass prism vs critical angle", ok ? "PASS" : "FAIL",
         fmt("%d TIR px (green <= %.3f), %d transmitted px (green >= %.3f), %d misclassified", tir,
             tirGreenMax, through, throughGreenMin, wrong) +
             (nf.empty() ? "" : ", " + nf),
         "fresnelDielectric k < 0 -> ks 1; media stack");
}

// ---- TIR around an air bubble (ior 1, strongly absorbing) at the centre of a glass sphere.
// A camera ray of impact parameter P has impact parameter P/n inside the glass and meets the
// bubble (radius rb) at sin(theta) = P/(n rb): it enters (and is absorbed) iff P < rb; for
// rb < P < n rb it is totally reflected, forever (concentric spheres keep P). So the dark disc
// has radius rb, not n rb: the critical angle in a nested medium.
TEST_F(RobustMedia, BubbleInGlassSphereShowsTirAtTheCriticalAngle) {
  Scene s;
  s.source = "bubble";
  Material glass;
  glass.cls = MaterialClass::Dielectric;
  glass.ior = 1.5f;
  Material air;
  air.cls = MaterialClass::Dielectric;
  air.ior = 1.0f;
  air.absorption = glm::vec3(200.0f);
  s.materials = {glass, air};
  const double R = 1.0, rb = 0.5, n = 1.5;
  s.spheres.push_back(Sphere{{0, 0, 0}, float(R), 0});
  s.spheres.push_back(Sphere{{0, 0, 0}, float(rb), 1});
  s.background = {1.0f, 1.0f, 1.0f};
  s.camera = Camera{{0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 36.0f};
  s.hasCamera = true;
  s.width = s.height = 48;
  RenderSettings rs;
  rs.maxDepth = 10;
  auto r = renderScene(s, rs, true);
  std::string nf = nonFiniteIn(r.out);
  int dark = 0, tir = 0, wrong = 0;
  double hiDark = 0.0, loTir = 1.0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      glm::dvec3 o(r.camera.from), d = primaryDir(r.camera, s.width, s.height, x + 0.5, y + 0.5);
      double P = glm::length(glm::cross(-o, d));  // distance of the ray's line from the centre
      float v = r.out.color.at(x, y)[0];
      if (P < 0.9 * rb) {
        ++dark;
        hiDark = std::fmax(hiDark, v);
        wrong += v > 0.5f;
      } else if (P > 1.03 * rb && P < 0.97 * n * rb) {
        ++tir;
        loTir = std::fmin(loTir, v);
        wrong += v < 0.9f;
      }
    }
  EXPECT_GT(dark, 40);
  EXPECT_GT(tir, 40);
  bool ok = nf.empty() && wrong == 0;
  EXPECT_TRUE(ok) << wrong << " misclassified pixels " << nf;
  report("TIR around an air bubble in a glass sphere (nested media)", ok ? "PASS" : "FAIL",
         fmt("%d px inside rb (L <= %.3f), %d px in the TIR annulus (L >= %.3f), %d misclassified", dark,
             hiDark, tir, loTir, wrong) +
             (nf.empty() ? "" : ", " + nf),
         "media stack: ni = 1.5 (glass), nt = 1 (bubble) -> TIR");
}

// ---- Beer's law from kappa x = 0 to 1e4 through a glass slab at normal incidence (the
// closed form of test_render_analytic.cpp): finite, non-negative, close to exp(-kappa D).
TEST_F(RobustMedia, BeerLawOverKappaTimesDistanceZeroToTenThousand) {
  struct Case {
    float kappa, D;
  };
  for (Case c : {Case{0.0f, 1.0f}, Case{1e-3f, 1.0f}, Case{1.0f, 1.0f}, Case{10.0f, 1.0f}, Case{100.0f, 1.0f},
                 Case{1e4f, 1.0f}, Case{1e-3f, 1e4f}, Case{1.0f, 1e4f}}) {
    Scene s;
    s.source = "beer";
    Material glass;
    glass.cls = MaterialClass::Dielectric;
    glass.ior = 1.5f;
    glass.absorption = glm::vec3(c.kappa);
    s.materials.push_back(glass);
    whitted::test::addBox(s, {-2, -2, -c.D}, {2, 2, 0}, 0);
    s.background = {1.0f, 1.0f, 1.0f};
    s.camera = Camera{{0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 10.0f};
    s.hasCamera = true;
    s.width = s.height = 3;
    RenderSettings rs;
    rs.maxDepth = 16;
    rs.minWeight = 1e-6f;
    auto r = renderScene(s, rs, true);
    std::string nf = nonFiniteIn(r.out);
    double R = 0.04, T = 1 - R, a = std::exp(-double(c.kappa) * c.D);
    double expect = R + T * T * R * a * a / (1 - R * R * a * a) + T * T * a / (1 - R * R * a * a);
    double beerExpect = T * T * a / (1 - R * R * a * a), got = r.out.color.at(1, 1)[0];
    // Relative error of the transmitted part (the reflected R is exact).
    double rel = beerExpect > 1e-30 ? std::fabs((got - (expect - beerExpect)) / beerExpect - 1.0) : 0.0;
    bool nonneg = got >= 0.0;
    bool ok = nf.empty() && nonneg && (beerExpect > 1e-30 ? rel < 2e-3 : std::fabs(got - R) < 1e-6);
    EXPECT_TRUE(ok) << "kappa " << c.kappa << " D " << c.D << ": got " << got << " expect " << expect << " "
                    << nf;
    report(fmt("Beer's law, kappa %g x D %g = %g", double(c.kappa), double(c.D), double(c.kappa) * c.D),
           ok ? "PASS" : "FAIL",
           fmt("L %.6g vs %.6g, transmitted part rel. error %.2g", got, expect, rel) +
               (nf.empty() ? "" : ", " + nf),
           "beerAttenuation: exp underflows to 0, never NaN; segments measured from the true surface points");
  }
}

}  // namespace
