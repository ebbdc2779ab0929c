#include "budget/cost_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace whitted::budget {

const char* rayKindName(int kind) {
  static const char* names[kRayKinds] = {"primary rays", "shadow rays", "secondary rays", "sky rays"};
  return kind >= 0 && kind < kRayKinds ? names[kind] : "?";
}

const PilotRow* CostModel::find(const std::string& variant) const {
  for (const PilotRow& r : rows)
    if (r.variant == variant) return &r;
  return nullptr;
}

std::string variantKey(const RenderSettings& s) {
  std::ostringstream k;
  k << toString(s.shadows);
  if (s.shadows == ShadowMode::Area) k << "x" << s.lightSamples;
  k << " " << toString(s.ambient);
  if (s.ambient == AmbientMode::Traced) k << "x" << s.ambientSamples;
  k << " depth " << s.maxDepth << " w " << s.minWeight << " metal " << s.metalSchlick << " nl "
    << s.polishedNl << " gh " << s.glassHighlightShadowed << " loop " << s.loopBudget << " spec "
    << s.specialize << " pp " << static_cast<int>(s.primaryPass) << " wf " << s.wavefront << " bvh "
    << s.bvhBins << "/" << s.bvhLeafSize << "/" << s.bvhSplits;
  const CameraOverride& c = s.camera;
  if (c.from) k << " from " << c.from->x << "," << c.from->y << "," << c.from->z;
  if (c.at) k << " at " << c.at->x << "," << c.at->y << "," << c.at->z;
  if (c.up) k << " up " << c.up->x << "," << c.up->y << "," << c.up->z;
  if (c.fovY) k << " fov " << *c.fovY;
  if (std::string d = describe(s.scene); !d.empty()) k << " " << d;
  return k.str();
}

std::vector<RenderSettings> pilotBands(const RenderSettings& target) {
  RenderSettings s = target;
  s.spp = 1;
  s.region = glm::ivec4(0);
  const int w = std::max(1, s.width), h = std::max(1, s.height);
  if (double(w) * h <= 2.0 * kPilotPixels || h < 4 * kPilotBandRows) return {s};
  // At least kPilotMinBands bands (4 left gears_s4 at 1280x720 predicted 48 % too slow: the
  // cost varies down the image), more where the image is narrow, one every h / bands rows, each starting
  // on a multiple of 8 rows (whole workgroups, as the target's tiles have them).
  const int bands = std::clamp((kPilotPixels + kPilotBandRows * w - 1) / (kPilotBandRows * w), kPilotMinBands,
                               h / kPilotBandRows);
  std::vector<RenderSettings> out;
  for (int k = 0; k < bands; ++k) {
    const int centre = static_cast<int>((2LL * k + 1) * h / (2LL * bands));
    const int y0 =
        std::clamp((centre - kPilotBandRows / 2) / kPilotBandRows * kPilotBandRows, 0, h - kPilotBandRows);
    RenderSettings b = s;
    b.region = glm::ivec4(0, y0, w, y0 + kPilotBandRows);
    out.push_back(b);
  }
  return out;
}

std::string pilotKey(const RenderSettings& target) {
  return variantKey(target) + " pilot " + std::to_string(target.width) + "x" + std::to_string(target.height) +
         " tile " + std::to_string(target.tileSize);
}

long long tilesOf(const RenderSettings& s) {
  const glm::ivec4 r = imageRegion(s);
  const long long t = std::max(1, s.tileSize);
  return ((r.z - r.x + t - 1) / t) * ((r.w - r.y + t - 1) / t);
}

double pilotWork(const CostModel& m, const PilotRow& r) {
  return std::max(0.0, r.ms - m.submitMs * (r.submissions * std::max(1, r.tiles) + std::max(1, r.renders)));
}

std::array<double, kRayKinds> kindCosts(const CostModel& m) {
  std::array<double, kRayKinds> cost{};
  std::array<bool, kRayKinds> active{};
  for (int k = 0; k < kRayKinds; ++k)
    for (const PilotRow& r : m.rows) active[k] = active[k] || r.rays[k] > 0;
  // One cost per ray for all kinds: the work over the rays.
  double work = 0, rays = 0;
  for (const PilotRow& r : m.rows) {
    work += pilotWork(m, r);
    for (double n : r.rays) rays += n;
  }
  const double shared = rays > 0 ? work / rays : 0.0;
  // Fewer pilots than kinds traced cannot tell the kinds apart: the shared cost until more
  // pilots are run.
  if (m.rows.size() < size_t(std::count(active.begin(), active.end(), true))) {
    for (int k = 0; k < kRayKinds; ++k) cost[k] = active[k] ? shared : 0.0;
    return cost;
  }
  // Non-negative least squares by elimination of the most negative coefficient: at most four
  // unknowns, so the normal equations are solved afresh each round. A ridge term of weight
  // kRidge pulls each cost towards the shared one, scaled by its column's mean square: the
  // ladder's pilots vary the kinds together (more samples, more of every kind), and without it
  // their noise decides the split.
  constexpr double kRidge = 0.02;
  for (int round = 0; round < kRayKinds; ++round) {
    std::vector<int> idx;
    for (int k = 0; k < kRayKinds; ++k)
      if (active[k]) idx.push_back(k);
    const size_t n = idx.size();
    if (n == 0) return cost;
    std::vector<double> a(n * (n + 1), 0.0);  // [A^T A | A^T y], row-major
    for (const PilotRow& r : m.rows) {
      const double px = std::max(1.0, r.pixels);
      const double y = pilotWork(m, r) / px;
      for (size_t i = 0; i < n; ++i) {
        const double xi = r.rays[idx[i]] / px;
        for (size_t j = 0; j < n; ++j) a[i * (n + 1) + j] += xi * r.rays[idx[j]] / px;
        a[i * (n + 1) + n] += xi * y;
      }
    }
    for (size_t i = 0; i < n; ++i) {
      double meanSquare = 0;
      for (const PilotRow& r : m.rows) {
        const double xi = r.rays[idx[i]] / std::max(1.0, r.pixels);
        meanSquare += xi * xi / double(m.rows.size());
      }
      a[i * (n + 1) + i] += kRidge * double(m.rows.size()) * meanSquare;
      a[i * (n + 1) + n] += kRidge * double(m.rows.size()) * meanSquare * shared;
    }
    bool singular = false;
    for (size_t c = 0; c < n && !singular; ++c) {  // Gauss-Jordan with partial pivoting
      size_t piv = c;
      for (size_t i = c + 1; i < n; ++i)
        if (std::abs(a[i * (n + 1) + c]) > std::abs(a[piv * (n + 1) + c])) piv = i;
      if (std::abs(a[piv * (n + 1) + c]) < 1e-18) {
        singular = true;
        break;
      }
      for (size_t j = 0; j <= n; ++j) std::swap(a[c * (n + 1) + j], a[piv * (n + 1) + j]);
      for (size_t i = 0; i < n; ++i) {
        if (i == c) continue;
        const double f = a[i * (n + 1) + c] / a[c * (n + 1) + c];
        for (size_t j = c; j <= n; ++j) a[i * (n + 1) + j] -= f * a[c * (n + 1) + j];
      }
    }
    std::vector<double> x(n, 0.0);
    int worst = -1;
    if (!singular) {
      for (size_t i = 0; i < n; ++i) x[i] = a[i * (n + 1) + n] / a[i * (n + 1) + i];
      for (size_t i = 0; i < n; ++i)
        if (x[i] < 0.0 && (worst < 0 || x[i] < x[size_t(worst)])) worst = static_cast<int>(i);
    } else {
      // Fewer independent rows than kinds: the kind traced least is dropped (its rays are
      // then counted at no cost, the others' costs absorb it).
      double least = 0;
      for (size_t i = 0; i < n; ++i) {
        double sum = 0;
        for (const PilotRow& r : m.rows) sum += r.rays[idx[i]];
        if (worst < 0 || sum < least) worst = static_cast<int>(i), least = sum;
      }
    }
    if (worst < 0) {
      for (size_t i = 0; i < n; ++i) cost[idx[i]] = x[i];
      return cost;
    }
    active[idx[size_t(worst)]] = false;
  }
  return cost;
}

Result<Prediction> predict(const CostModel& m, const RenderSettings& s, double load) {
  if (s.width <= 0 || s.height <= 0) return Error{"predict: image size not resolved"};
  const PilotRow* row = m.find(pilotKey(s));
  if (!row) return Error{"predict: no pilot of these settings in the model"};
  const glm::ivec4 reg = imageRegion(s);
  const double px = double(reg.z - reg.x) * (reg.w - reg.y);
  const double scale = px * s.spp / std::max(1.0, row->pixels);
  Prediction p;
  // Submissions: one per tile and sample, the pilot's resume rounds in each, and the last
  // timestamp's.
  const double tileSamples = double(tilesOf(s)) * s.spp;
  const double subs = tileSamples * std::max(1.0, row->submissions) + 1.0;
  p.parts.push_back({"submissions", subs, m.submitMs, subs * m.submitMs});
  const double work = pilotWork(m, *row) * scale;
  const std::array<double, kRayKinds> c = kindCosts(m);
  double fitted = 0;
  for (int k = 0; k < kRayKinds; ++k) fitted += c[k] * row->rays[k];
  for (int k = 0; k < kRayKinds; ++k) {
    const double count = row->rays[k] * scale;
    // The pilot's own work split by the fitted costs (all of it on the camera rays when no
    // cost could be fitted), so that the parts add up to the pilot's measured work.
    const double share = fitted > 0 ? c[k] * row->rays[k] / fitted : (k == kPrimaryRays ? 1.0 : 0.0);
    const double ms = work * share;
    p.parts.push_back({rayKindName(k), count, count > 0 ? ms / count : 0.0, ms});
  }
  p.load = load;
  for (Component& part : p.parts) {
    part.ms *= load;
    part.unitMs *= load;
    p.ms += part.ms;
  }
  return p;
}

nlohmann::json toJson(const CostModel& m) {
  nlohmann::json j;
  j["version"] = m.version;
  j["device"] = m.device;
  j["scene_sha256"] = m.sceneSha;
  j["submit_ms"] = m.submitMs;
  j["probe_ms"] = m.probeMs;
  j["probe_size"] = {m.probeWidth, m.probeHeight};
  nlohmann::json rows = nlohmann::json::array();
  for (const PilotRow& r : m.rows)
    rows.push_back({{"variant", r.variant},
                    {"width", r.width},
                    {"height", r.height},
                    {"ms", r.ms},
                    {"submissions", r.submissions},
                    {"tiles", r.tiles},
                    {"renders", r.renders},
                    {"pixels", r.pixels},
                    {"rays", r.rays}});
  j["pilots"] = rows;
  if (m.estimate.measured()) j["estimate"] = toJson(m.estimate);
  return j;
}

Result<CostModel> modelFromJson(const nlohmann::json& j) {
  try {
    CostModel m;
    m.version = j.at("version").get<int>();
    if (m.version != kModelVersion) return Error{"cost model of version " + std::to_string(m.version)};
    m.device = j.at("device").get<std::string>();
    m.sceneSha = j.at("scene_sha256").get<std::string>();
    m.submitMs = j.at("submit_ms").get<double>();
    m.probeMs = j.at("probe_ms").get<double>();
    m.probeWidth = j.at("probe_size").at(0).get<int>();
    m.probeHeight = j.at("probe_size").at(1).get<int>();
    for (const nlohmann::json& r : j.at("pilots")) {
      PilotRow row;
      row.variant = r.at("variant").get<std::string>();
      row.width = r.at("width").get<int>();
      row.height = r.at("height").get<int>();
      row.ms = r.at("ms").get<double>();
      row.submissions = r.at("submissions").get<double>();
      row.rays = r.at("rays").get<std::array<double, kRayKinds>>();
      row.tiles = std::max(1, r.at("tiles").get<int>());
      row.renders = std::max(1, r.at("renders").get<int>());
      row.pixels = r.at("pixels").get<double>();
      m.rows.push_back(std::move(row));
    }
    if (j.contains("estimate")) {
      auto e = estimateFromJson(j.at("estimate"));
      if (!e) return e.error();
      m.estimate = *e;
    }
    return m;
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("cost model: ") + e.what()};
  }
}

}  // namespace whitted::budget
