// Pixel values of analytic scenes against closed forms computed here in double precision,
// independently of the shader library: a diffuse sphere under a point light with each ambient
// form, a mirror sphere against a constant background, a glass slab at normal incidence, and
// a sphere's single-sample soft shadow on a plane (docs/MODEL.md).
#include <cmath>
#include <cstdio>

#include "render_util.h"

namespace {

using whitted::AmbientMode;
using whitted::Camera;
using whitted::Light;
using whitted::Material;
using whitted::MaterialClass;
using whitted::RenderSettings;
using whitted::Scene;
using whitted::ShadowMode;
using whitted::Sphere;
using whitted::test::primaryDir;
using whitted::test::renderScene;

using RenderAnalytic = whitted::test::GpuTest;

// Nearest positive hit of a ray with a sphere, or -1.
double hitSphere(glm::dvec3 o, glm::dvec3 d, glm::dvec3 c, double r) {
  glm::dvec3 f = o - c;
  double b = glm::dot(f, d);
  double disc = b * b - (glm::dot(f, f) - r * r);
  if (disc < 0) return -1;
  double t = -b - std::sqrt(disc);
  return t > 0 ? t : -1;
}

Scene diffuseSphereScene(glm::vec3 kd, glm::vec3 lightPos, glm::vec3 le) {
  Scene s;
  s.source = "analytic";
  Material m;
  m.cls = MaterialClass::Diffuse;
  m.kd = kd;
  s.materials.push_back(m);
  s.spheres.push_back(Sphere{{0, 0, 0}, 1.0f, 0});
  s.lights.push_back(Light{lightPos, le, 0.0f});
  s.ambient.up = {0, 1, 0};
  s.ambient.sky = {0.3f, 0.2f, 0.1f};
  s.ambient.ground = {0.05f, 0.1f, 0.2f};
  s.background = {0, 0, 0};
  s.camera = Camera{{0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 40.0f};
  s.hasCamera = true;
  s.width = 48;
  s.height = 48;
  return s;
}

glm::dvec3 ambientClosedForm(AmbientMode mode, glm::dvec3 n, const Scene& s) {
  glm::dvec3 A(s.ambient.sky), B(s.ambient.ground);
  double c = glm::dot(n, glm::dvec3(s.ambient.up));
  double sinT = std::sqrt(std::max(0.0, 1.0 - c * c));
  switch (mode) {
    case AmbientMode::Constant: return 0.5 * (A + B);
    case AmbientMode::Paper:  // the authors' code, docs/MODEL.md "Ambient"
      return c > 0 ? (1 - sinT / 2) * A + (sinT / 2) * B : (sinT / 2) * A + (1 - sinT / 2) * B;
    case AmbientMode::Exact: return 0.5 * (1 + c) * A + 0.5 * (1 - c) * B;
    case AmbientMode::Traced: break;
  }
  return {};
}

// Lit, ambient-only and near-terminator pixels of a diffuse sphere under each ambient form:
// L = kd la + kd le max(n.l, 0), with no shadowing from the convex sphere itself.
TEST_F(RenderAnalytic, DiffuseSphereUnderPointLightMatchesEquation1) {
  Scene s = diffuseSphereScene({0.7f, 0.5f, 0.3f}, {3, 2, 3}, {1.0f, 0.9f, 0.8f});
  for (AmbientMode mode : {AmbientMode::Constant, AmbientMode::Paper, AmbientMode::Exact}) {
    RenderSettings rs;
    rs.ambient = mode;
    rs.shadows = ShadowMode::Hard;
    auto r = renderScene(s, rs);
    int checked = 0, lit = 0, unlit = 0, terminator = 0;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        glm::dvec3 o(r.camera.from), d = primaryDir(r.camera, s.width, s.height, x + 0.5, y + 0.5);
        double t = hitSphere(o, d, {0, 0, 0}, 1.0);
        const float* px = r.out.color.at(x, y);
        if (t < 0) {
          EXPECT_EQ(px[0], 0.0f) << "background pixel " << x << "," << y;
          continue;
        }
        glm::dvec3 p = o + t * d, n = glm::normalize(p);
        if (std::fabs(glm::dot(n, -d)) < 0.15) continue;  // silhouette: hit/miss is resolution-sensitive
        glm::dvec3 l = glm::normalize(glm::dvec3(s.lights[0].position) - p);
        double nl = glm::dot(n, l);
        glm::dvec3 kd(s.materials[0].kd), le(s.lights[0].color);
        glm::dvec3 expect = kd * ambientClosedForm(mode, n, s) + kd * le * std::max(nl, 0.0);
        for (int c = 0; c < 3; ++c)
          EXPECT_NEAR(px[c], expect[c], 2e-3 + 2e-3 * expect[c])
              << "pixel " << x << "," << y << " channel " << c << " n.l " << nl << " mode " << int(mode);
        ++checked;
        (nl > 0.05 ? lit : nl < -0.05 ? unlit : terminator)++;
      }
    EXPECT_GT(lit, 100);
    EXPECT_GT(unlit, 50);
    EXPECT_GT(terminator, 5);
    EXPECT_GT(checked, 400);
  }
}

// A metal sphere with ks against a constant background and no lights: every pixel of the
// sphere shows ks times the background (one reflection, nothing else to see).
TEST_F(RenderAnalytic, MirrorSphereReflectsTheBackground) {
  Scene s = diffuseSphereScene({0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  s.lights.clear();
  s.materials[0].cls = MaterialClass::Metal;
  s.materials[0].ks = {0.9f, 0.6f, 0.3f};
  s.background = {0.5f, 0.8f, 1.0f};
  RenderSettings rs;
  auto r = renderScene(s, rs);
  int sphere = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      glm::dvec3 o(r.camera.from), d = primaryDir(r.camera, s.width, s.height, x + 0.5, y + 0.5);
      bool hit = hitSphere(o, d, {0, 0, 0}, 1.0) > 0;
      const float* px = r.out.color.at(x, y);
      for (int c = 0; c < 3; ++c) {
        float expect = hit ? s.materials[0].ks[c] * s.background[c] : s.background[c];
        EXPECT_NEAR(px[c], expect, 1e-5f) << x << "," << y;
      }
      sphere += hit;
    }
  EXPECT_GT(sphere, 300);
}

// A glass slab of thickness D, index n and extinction kappa seen at normal incidence through
// its centre, against a uniform background b and nothing else: with R = ((n-1)/(n+1))^2 (Schlick
// at normal incidence is exact), T = 1 - R and a = exp(-kappa D), summing every internal bounce,
//   L / b = R + T^2 R a^2 / (1 - R^2 a^2) + T^2 a / (1 - R^2 a^2).
TEST_F(RenderAnalytic, GlassSlabAtNormalIncidenceFollowsFresnelAndBeer) {
  Scene s;
  s.source = "slab";
  Material glass;
  glass.cls = MaterialClass::Dielectric;
  glass.ior = 1.5f;
  glass.absorption = {0.1f, 0.5f, 2.0f};
  s.materials.push_back(glass);
  const float D = 0.8f;
  // Wide enough that the 30 degree view never sees its sides; small enough that the ray-origin
  // offset (scene diagonal x 2^-20 near the origin, offset.glsl) shortens the path inside by
  // only ~1e-5 of D.
  whitted::test::addBox(s, {-5, -5, -D / 2}, {5, 5, D / 2}, 0);
  s.background = {0.9f, 0.7f, 0.5f};
  s.camera = Camera{{0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 30.0f};
  s.hasCamera = true;
  s.width = s.height = 9;  // odd: the centre pixel's ray is exactly the view axis
  RenderSettings rs;
  rs.maxDepth = 16;  // kMaxRayDepth: R^32 of the truncated tail is far below float precision
  rs.minWeight = 0.0f;
  auto r = renderScene(s, rs);
  const float* px = r.out.color.at(4, 4);
  double R = std::pow((1.5 - 1.0) / 2.5, 2), T = 1 - R;
  for (int c = 0; c < 3; ++c) {
    double a = std::exp(-double(glass.absorption[c]) * D);
    double expect =
        s.background[c] * (R + T * T * R * a * a / (1 - R * R * a * a) + T * T * a / (1 - R * R * a * a));
    // Measured on lavapipe: 8.9e-8, 1.4e-7 and 8.5e-8 relative in the three channels, float
    // precision. Before Beer's law was measured from the true surface points (RayTask::tStart)
    // the segments inside were short by about two ray-origin offsets, 1.5e-6, 6.6e-6 and
    // 2.2e-5 relative (and 4.4e-4 with the old offset floor): 1e-6 relative tells them apart
    // and pins Fresnel's R to 2.5e-5 relative.
    EXPECT_NEAR(px[c], expect, 5e-5 * expect) << "channel " << c;
  }
}

// docs/MODEL.md "Soft shadows": a sphere occluder over a diffuse plane lit by a
// spherical light; each plane pixel must follow s = 1 / 0 / 3 tau^2 - 2 tau^3 exactly.
TEST_F(RenderAnalytic, SoftShadowOfASphereFollowsTheModelFormula) {
  Scene s;
  s.source = "soft";
  Material floor;
  floor.kd = {0.8f, 0.8f, 0.8f};
  s.materials.push_back(floor);
  whitted::test::addQuad(s, {-4, 0, -4}, {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}, 0);
  const glm::dvec3 c(0, 1, 0);
  const double R = 0.4, rL = 0.6;
  const glm::dvec3 lightPos(0.3, 4, 0.2);
  s.spheres.push_back(Sphere{glm::vec3(c), float(R), 0});
  s.lights.push_back(Light{glm::vec3(lightPos), {1, 1, 1}, float(rL)});
  s.ambient.sky = s.ambient.ground = {0, 0, 0};
  s.camera = Camera{{0, 6, 0.01f}, {0, 0, 0}, {0, 1, 0}, 60.0f};
  s.hasCamera = true;
  s.width = s.height = 64;
  RenderSettings rs;
  rs.shadows = ShadowMode::Soft;
  rs.ambient = AmbientMode::Constant;
  auto r = renderScene(s, rs);
  int umbra = 0, penumbra = 0, lit = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      glm::dvec3 o(r.camera.from), d = primaryDir(r.camera, s.width, s.height, x + 0.5, y + 0.5);
      if (hitSphere(o, d, c, R) > 0 || d.y >= 0) continue;
      double t = -o.y / d.y;
      glm::dvec3 p = o + t * d;
      if (std::fabs(p.x) > 3.9 || std::fabs(p.z) > 3.9) continue;
      glm::dvec3 toL = lightPos - p;
      double dL = glm::length(toL);
      glm::dvec3 dh = toL / dL;
      double t0 = glm::dot(c - p, dh), sh = 1;
      if (t0 > 0 && t0 < dL) {
        double b = rL * t0 / dL, dist = glm::length(t0 * dh - (c - p));
        if (dist < R) sh = 0;
        else if (dist <= R + b) {
          double tau = (dist - R) / b;
          sh = 3 * tau * tau - 2 * tau * tau * tau;
        }
      }
      double expect = 0.8 * sh * dh.y;  // kd le s (n.l), n = +y
      float got = r.out.color.at(x, y)[0];
      EXPECT_NEAR(got, expect, 2e-3) << "pixel " << x << "," << y << " s " << sh;
      (sh == 0 ? umbra : sh == 1 ? lit : penumbra)++;
    }
  EXPECT_GT(umbra, 10);
  EXPECT_GT(penumbra, 50);
  EXPECT_GT(lit, 500);
}

// A textured sphere shows its texture: spheres get longitude/latitude coordinates,
// u = atan2(-z, x) / 2pi + 1/2 around +y and v from the south pole, so with a texture of four
// bands in u (red, green, blue, white) the sphere's +x side (u = 1/2) is blue and its -x side
// (u = 0 or 1, the seam between white and red) red to white. Without coordinates the whole
// sphere would be one texel's colour.
TEST_F(RenderAnalytic, TexturedSphereShowsItsTexture) {
  Scene s;
  s.source = "textured sphere";
  whitted::Texture t;
  t.width = 4;
  t.height = 1;
  t.rgba = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255};
  s.textures.push_back(t);
  Material m;
  m.kd = glm::vec3(1.0f);
  m.texture = 0;
  s.materials = {m};
  s.spheres.push_back(Sphere{{0.0f, 0.0f, 0.0f}, 1.0f, 0});
  s.background = glm::vec3(0.0f);
  s.ambient.sky = s.ambient.ground = glm::vec3(1.0f);  // constant la = 1: the pixel is kd
  whitted::test::setView(s, {0.0f, 0.0f, -4.0f}, {0.0f, 0.0f, 0.0f}, 40.0f, 33, 17);
  RenderSettings rs;
  rs.ambient = AmbientMode::Constant;
  rs.maxDepth = 0;
  auto r = renderScene(s, rs);
  // Seen from -z with +y up, the sphere's +x side is on the image's left.
  const float* left = r.out.color.at(11, 8);
  const float* right = r.out.color.at(21, 8);
  EXPECT_GT(left[2], 0.5f);  // blue
  EXPECT_LT(left[0], 0.2f);
  EXPECT_GT(right[0], 0.5f);  // red to white, at the seam
}

}  // namespace
