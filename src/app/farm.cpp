// `whitted farm`: renders spread over a Slurm cluster (docs/farm.md). The work is cut into
// units, a frame of a sequence times a rectangle of its image (render --region), that put
// together equal the local render bit for bit. Slurm schedules them; whitted only writes
// files into the farm's folder DIR, which must be on a filesystem every node sees:
//   DIR/manifest.json               the units, the settings, the scene's files and their SHA-256,
//                                   the Slurm submissions (array and assembling job ids)
//   DIR/parts/fFFFFF_tTTT.*.pfm     a unit's beauty, depth and normal (atomic writes)
//   DIR/parts/fFFFFF_tTTT.json      its record: the parts' SHA-256 (written last: a unit is
//                                   done when its record's checksums match its parts)
//   DIR/failed/fFFFFF_tTTT.json     why a unit failed (node, time, message), until it succeeds
//   DIR/logs/                       the tasks' Slurm output
//   DIR/frame_NNNN.exr, .pfm        each frame, assembled once all its units are done
// The subcommands: submit (and submit --resume), run-unit (what an array task runs), assemble
// (the dependent job), status and wait (which resubmits what a killed task left undone).
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/commands.h"
#include "render/gpu_scene.h"
#include "render/renderer.h"
#include "render/scene_player.h"
#include "render/sequence.h"
#include "util/cancel.h"
#include "util/process.h"
#include "util/sha256.h"

namespace whitted::app {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

constexpr const char* kFormat = "whitted-farm 1";

std::string jsonText(const json& j) { return j.dump(1, ' ', false, json::error_handler_t::replace) + "\n"; }

Status writeText(const std::string& path, const std::string& text) {
  return writeFileAtomic(path, std::vector<uint8_t>(text.begin(), text.end()));
}

Result<json> readJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open"};
  try {
    return json::parse(in);
  } catch (const std::exception& e) {
    return Error{path + ": " + e.what()};
  }
}

// ---- The scene's files: the scene and every file it references, hashed at submission.

// The files a scene file reads besides itself: a glTF file's buffers and images, a JSON
// scene's textures and mesh files (and theirs); data URIs are not files.
void referencedFiles(const fs::path& scene, std::vector<fs::path>& out, int depth = 0) {
  if (depth > 8) return;
  std::string ext = scene.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".gltf" && ext != ".json") return;  // .glb embeds its buffers; .nff references nothing
  std::ifstream in(scene);
  json doc = json::parse(in, nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) return;
  auto add = [&](const json& uri) {
    if (!uri.is_string()) return;
    std::string u = uri.get<std::string>();
    if (u.empty() || u.rfind("data:", 0) == 0) return;
    fs::path p = scene.parent_path() / u;
    out.push_back(fs::absolute(p).lexically_normal());
    if (ext == ".json") referencedFiles(out.back(), out, depth + 1);
  };
  if (ext == ".gltf") {
    for (const char* key : {"buffers", "images"})
      if (doc.contains(key) && doc[key].is_array())
        for (const json& b : doc[key])
          if (b.is_object() && b.contains("uri")) add(b["uri"]);
    return;
  }
  if (doc.contains("materials") && doc["materials"].is_object())
    for (const auto& [name, m] : doc["materials"].items())
      if (m.is_object() && m.contains("texture")) add(m["texture"]);
  if (doc.contains("objects") && doc["objects"].is_array())
    for (const json& o : doc["objects"])
      if (o.is_object() && o.contains("file")) add(o["file"]);
}

// ---- Units and their files.

struct Manifest {
  json doc;
  int tiles() const { return static_cast<int>(doc["tiles"].size()); }
  int frames() const { return static_cast<int>(doc["frames"].size()); }
  int units() const { return tiles() * frames(); }
  double time(int frame) const { return doc["frames"][size_t(frame)].get<double>(); }
  glm::ivec4 tile(int t) const {
    const json& r = doc["tiles"][size_t(t)];
    return {r[0].get<int>(), r[1].get<int>(), r[2].get<int>(), r[3].get<int>()};
  }
};

std::string manifestPath(const std::string& dir) { return dir + "/manifest.json"; }

Result<Manifest> readManifest(const std::string& dir) {
  auto j = readJson(manifestPath(dir));
  if (!j) return Error{j.error().message + " (not a farm folder?)"};
  if (!j->is_object() || j->value("format", "") != kFormat)
    return Error{manifestPath(dir) + ": not a whitted farm manifest (" + kFormat + ")"};
  return Manifest{std::move(j.value())};
}

std::string unitName(int unit, int tiles) {
  char b[32];
  std::snprintf(b, sizeof b, "f%05d_t%03d", unit / tiles, unit % tiles);
  return b;
}

std::string framePath(const std::string& dir, int frame, const char* ext) {
  char b[32];
  std::snprintf(b, sizeof b, "/frame_%04d.%s", frame, ext);
  return dir + b;
}

const char* const kLayers[3] = {"rgb", "depth", "normal"};

std::string partPath(const std::string& dir, const std::string& unit, const char* layer) {
  return dir + "/parts/" + unit + "." + layer + ".pfm";
}
std::string recordPath(const std::string& dir, const std::string& unit) {
  return dir + "/parts/" + unit + ".json";
}
std::string failurePath(const std::string& dir, const std::string& unit) {
  return dir + "/failed/" + unit + ".json";
}

// Whether a unit is done: its record exists and every part's checksum matches it. A record
// whose parts do not match (a corrupt or missing part) is removed, so the unit is rendered again.
bool unitDone(const std::string& dir, const std::string& unit, std::string* problem = nullptr) {
  auto rec = readJson(recordPath(dir, unit));
  if (!rec) return false;
  for (const char* layer : kLayers) {
    auto h = sha256File(partPath(dir, unit, layer));
    if (!h || !rec->contains(layer) || (*rec)[layer] != *h) {
      if (problem) *problem = unit + ": the " + std::string(layer) + " part does not match its checksum";
      fs::remove(recordPath(dir, unit));
      return false;
    }
  }
  return true;
}

std::string hostName() {
  char b[256] = "";
  gethostname(b, sizeof b - 1);
  return b;
}

void recordFailure(const std::string& dir, const Manifest& m, int unit, const std::string& message) {
  json f;
  f["unit"] = unitName(unit, m.tiles());
  f["frame"] = unit / m.tiles();
  f["time"] = m.time(unit / m.tiles());
  f["node"] = hostName();
  f["message"] = message;
  (void)writeText(failurePath(dir, unitName(unit, m.tiles())), jsonText(f));
}

// ---- Slurm.

std::string shellQuote(const std::string& s) {
  std::string out(1, '\'');
  for (char c : s) {
    if (c == '\'') out.append("'\\''");
    else out.push_back(c);
  }
  out.push_back('\'');
  return out;
}

Result<std::string> slurm(const std::vector<std::string>& argv) {
  auto r = runProcess(argv, 60.0);
  if (!r) return Error{r.error().message + " (is Slurm installed and SLURM_CONF set? tools/local-slurm.sh)"};
  std::string out = r->output;
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  if (r->exitCode != 0) return Error{argv[0] + " failed (exit " + std::to_string(r->exitCode) + "): " + out};
  return out;
}

// Submits the units: an array of ceil(units / perTask) tasks, each rendering its share, and
// the assembling job after it (afterok). Appends the submission to the manifest.
Result<json> submitUnits(Manifest& m, const std::string& dir, const std::vector<int>& units, bool hold) {
  const json& sl = m.doc["slurm"];
  int perTask = std::max(1, sl.value("units_per_task", 1));
  json sub;
  sub["tasks"] = json::array();
  for (size_t i = 0; i < units.size(); i += size_t(perTask)) {
    json task = json::array();
    for (size_t k = i; k < std::min(units.size(), i + size_t(perTask)); ++k) task.push_back(units[k]);
    sub["tasks"].push_back(task);
  }
  size_t index = m.doc["submissions"].size();
  const std::string whitted = m.doc["whitted"].get<std::string>();
  std::vector<std::string> common = {"sbatch", "--parsable", "--requeue"};
  if (!sl.value("partition", "").empty()) common.push_back("--partition=" + sl.value("partition", ""));
  if (!sl.value("account", "").empty()) common.push_back("--account=" + sl.value("account", ""));
  if (!sl.value("time_limit", "").empty()) common.push_back("--time=" + sl.value("time_limit", ""));
  std::vector<std::string> array = common;
  array.insert(array.end(),
               {"--job-name=whitted-farm", "--array=0-" + std::to_string(sub["tasks"].size() - 1),
                "--cpus-per-task=" + std::to_string(sl.value("cpus_per_task", 1)),
                "--output=" + dir + "/logs/%A_%a.log", "--open-mode=append"});
  if (sl.value("gpus_per_task", 0) > 0)
    array.push_back("--gres=gpu:" + std::to_string(sl.value("gpus_per_task", 0)));
  if (hold) array.push_back("--hold");
  array.insert(array.end(),
               {"--wrap", "exec " + shellQuote(whitted) + " farm run-unit " + shellQuote(dir) +
                              " --submission " + std::to_string(index) + " --task \"$SLURM_ARRAY_TASK_ID\""});
  // The manifest names the tasks before any of them can start.
  m.doc["submissions"].push_back(sub);
  Status st = writeText(manifestPath(dir), jsonText(m.doc));
  if (!st) return st.error();
  auto arrayId = slurm(array);
  if (!arrayId) {  // nothing was submitted: the manifest forgets the submission again
    m.doc["submissions"].erase(index);
    (void)writeText(manifestPath(dir), jsonText(m.doc));
    return arrayId.error();
  }
  std::string id = arrayId->substr(0, arrayId->find(';'));
  std::vector<std::string> assemble = common;
  assemble.insert(assemble.end(),
                  {"--job-name=whitted-farm-assemble", "--dependency=afterok:" + id,
                   "--kill-on-invalid-dep=yes", "--output=" + dir + "/logs/assemble_%j.log", "--wrap",
                   "exec " + shellQuote(whitted) + " farm assemble " + shellQuote(dir)});
  auto assembleId = slurm(assemble);
  if (!assembleId) return assembleId.error();
  json& s = m.doc["submissions"][index];
  s["array"] = id;
  s["assemble"] = assembleId->substr(0, assembleId->find(';'));
  st = writeText(manifestPath(dir), jsonText(m.doc));
  if (!st) return st.error();
  return s;
}

// The states of this farm's jobs still in Slurm's queue: "ARRAY_TASK" or "JOB" -> state.
Result<std::map<std::string, std::string>> queued(const Manifest& m) {
  std::string ids;
  for (const json& s : m.doc["submissions"])
    for (const char* k : {"array", "assemble"})
      if (s.contains(k)) {
        if (!ids.empty()) ids.push_back(',');
        ids.append(s[k].get<std::string>());
      }
  std::map<std::string, std::string> out;
  if (ids.empty()) return out;
  auto q = slurm({"squeue", "-h", "-r", "-j", ids, "-o", "%i|%T"});
  if (!q) {
    // squeue refuses ids that have all left the queue: nothing is queued.
    if (q.error().message.find("Invalid job id") != std::string::npos) return out;
    return q.error();
  }
  std::istringstream in(*q);
  std::string line;
  while (std::getline(in, line)) {
    size_t bar = line.find('|');
    if (bar != std::string::npos) out[line.substr(0, bar)] = line.substr(bar + 1);
  }
  return out;
}

// The units of the tasks still queued, by state (RUNNING, PENDING, ...).
std::map<int, std::string> queuedUnits(const Manifest& m, const std::map<std::string, std::string>& q) {
  std::map<int, std::string> out;
  for (const json& s : m.doc["submissions"]) {
    if (!s.contains("array")) continue;
    std::string id = s["array"].get<std::string>();
    for (size_t t = 0; t < s["tasks"].size(); ++t) {
      auto it = q.find(id + "_" + std::to_string(t));
      if (it == q.end()) it = q.find(id);  // an array none of whose tasks has started yet
      if (it == q.end()) continue;
      for (const json& u : s["tasks"][t]) out[u.get<int>()] = it->second;
    }
  }
  return out;
}

// ---- Rendering units (run-unit) and assembling frames.

// The render settings of the manifest: its knobs applied again, the image size, the device.
Result<RenderSettings> settingsOf(const Manifest& m) {
  RenderSettings s;
  const json& k = m.doc["knobs"];
  for (size_t i = 0; i + 1 < k.size(); i += 2) {
    bool known = false;
    Status st = applyKnob(s, k[i].get<std::string>(), k[i + 1].get<std::string>(), &known);
    if (!st) return st.error();
  }
  s.width = m.doc["width"].get<int>();
  s.height = m.doc["height"].get<int>();
  return s;
}

// Checks the scene's files against their hashes at submission.
Status checkFiles(const Manifest& m) {
  for (const json& f : m.doc["files"]) {
    std::string path = f["path"].get<std::string>();
    auto h = sha256File(path);
    if (!h) return Error{path + ": missing since the submission (" + h.error().message + ")"};
    if (*h != f["sha256"].get<std::string>())
      return Error{path + ": changed after submission (sha256 " +
                   f["sha256"].get<std::string>().substr(0, 12) + "... then, " + h->substr(0, 12) +
                   "... now); submit again"};
  }
  return okStatus();
}

int assembleFrames(const std::string& dir, const Manifest& m, std::vector<std::string>& problems,
                   const std::set<int>* only);

int runUnits(const std::string& dir, int submission, int task) {
  auto m = readManifest(dir);
  if (!m) {
    std::fprintf(stderr, "whitted: %s\n", m.error().message.c_str());
    return 1;
  }
  const json& subs = m->doc["submissions"];
  if (submission < 0 || size_t(submission) >= subs.size() || task < 0 ||
      size_t(task) >= subs[size_t(submission)]["tasks"].size()) {
    std::fprintf(stderr, "whitted: %s: no task %d in submission %d\n", dir.c_str(), task, submission);
    return 1;
  }
  std::vector<int> units;
  for (const json& u : subs[size_t(submission)]["tasks"][size_t(task)]) units.push_back(u.get<int>());
  const int tiles = m->tiles();
  auto failAll = [&](const std::string& message) {
    for (int u : units)
      if (!unitDone(dir, unitName(u, tiles))) recordFailure(dir, *m, u, message);
    std::fprintf(stderr, "whitted: farm task %d on %s: %s\n", task, hostName().c_str(), message.c_str());
    return 1;
  };
  // Half-written parts a killed task left (writeFileAtomic's temporary files) go first.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir + "/parts", ec))
    for (int u : units)
      if (e.path().filename().string().rfind(unitName(u, tiles) + ".", 0) == 0 &&
          e.path().filename().string().find(".tmp") != std::string::npos)
        fs::remove(e.path(), ec);
  Status st = checkFiles(*m);
  if (!st) return failAll(st.error().message);
  auto settings = settingsOf(*m);
  if (!settings) return failAll(settings.error().message);
  RenderSettings s = *settings;
  vk::ContextOptions co;
  co.validation = m->doc.value("validation", false);
  co.device = m->doc.value("device", "");
  auto ctx = vk::createContext(co);
  if (!ctx) return failAll("no Vulkan device on this node: " + ctx.error().message);
  const std::string scenePath = m->doc["scene"].get<std::string>();
  std::optional<Scene> scene;
  std::optional<CompiledScene> compiled;
  std::optional<GpuScene> gpu;
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<ScenePlayer> player;
  for (int u : units) {
    const std::string name = unitName(u, tiles);
    if (unitDone(dir, name)) continue;
    if (cancelRequested()) return 130;
    const int frame = u / tiles;
    const double t = m->time(frame);
    auto t0 = std::chrono::steady_clock::now();
    auto fail = [&](const std::string& message) {
      recordFailure(dir, *m, u, message);
      std::fprintf(stderr, "whitted: farm unit %s (frame %d, time %.6g s) on %s: %s\n", name.c_str(), frame,
                   t, hostName().c_str(), message.c_str());
      return validationVerdict(**ctx, 1);
    };
    // The scene at the unit's time: loaded for the first unit (as `render --time t` loads it),
    // posed for the others.
    s.scene.time = t;
    if (!scene) {
      auto loaded = loadSceneFor(scenePath, s);
      if (!loaded) return fail(loaded.error().message);
      scene = std::move(loaded.value());
      auto c = compileScene(*scene, s);
      if (!c) return fail(c.error().message);
      compiled = std::move(c.value());
      auto g = uploadScene(**ctx, *compiled);
      if (!g) return fail(g.error().message);
      gpu = std::move(g.value());
      renderer = std::make_unique<Renderer>(**ctx, *compiled, *gpu);
      player = std::make_unique<ScenePlayer>(**ctx, *scene, *compiled, *gpu, s, false);
    } else if (scene->time != t) {
      st = player->poseAt(t);
      if (!st) return fail(st.error().message);
    }
    auto camera = resolveCamera(*scene, *compiled, s);
    if (!camera) return fail(scenePath + ": " + camera.error().message);
    s.region = m->tile(u % tiles);
    auto out = renderer->render(*camera, s, true);
    if (!out) return fail(out.error().message);
    if (out->rays.truncated > 0) return fail("the driver cut invocations short (its loop limit)");
    const Image* images[3] = {&out->color, &out->depth, &out->normal};
    json rec;
    rec["unit"] = name;
    for (int l = 0; l < 3; ++l) {
      std::string path = partPath(dir, name, kLayers[l]);
      st = writePfm(path, *images[l]);
      if (!st) return fail(st.error().message);
      auto h = sha256File(path);
      if (!h) return fail(h.error().message);
      rec[kLayers[l]] = *h;
    }
    rec["node"] = hostName();
    rec["render_ms"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    st = writeText(recordPath(dir, name), jsonText(rec));
    if (!st) return fail(st.error().message);
    fs::remove(failurePath(dir, name), ec);
  }
  // The frames this task finished are assembled now (the assembling job finds the rest);
  // a frame whose other tiles another task still renders waits for that one.
  std::set<int> frames;
  for (int u : units) frames.insert(u / tiles);
  std::vector<std::string> problems;
  assembleFrames(dir, *m, problems, &frames);
  return validationVerdict(**ctx, 0);
}

// Assembles every frame whose units are all done (and not assembled yet). Returns the frames
// still missing; `problems` gets the units whose parts failed their checksums.
// `only` (optional): just these frames.
int assembleFrames(const std::string& dir, const Manifest& m, std::vector<std::string>& problems,
                   const std::set<int>* only = nullptr) {
  const int tiles = m.tiles();
  const int w = m.doc["width"].get<int>(), h = m.doc["height"].get<int>();
  int missing = 0;
  for (int f = 0; f < m.frames(); ++f) {
    if (only && !only->count(f)) continue;
    if (fs::exists(framePath(dir, f, "exr")) && fs::exists(framePath(dir, f, "pfm"))) continue;
    bool ready = true;
    for (int t = 0; t < tiles; ++t) {
      std::string problem;
      if (!unitDone(dir, unitName(f * tiles + t, tiles), &problem)) {
        ready = false;
        if (!problem.empty()) problems.push_back(problem);
      }
    }
    if (!ready) {
      ++missing;
      continue;
    }
    Image whole[3] = {Image(w, h, 3), Image(w, h, 1), Image(w, h, 3)};
    bool ok = true;
    for (int t = 0; t < tiles && ok; ++t) {
      glm::ivec4 r = m.tile(t);
      for (int l = 0; l < 3 && ok; ++l) {
        auto part = readPfm(partPath(dir, unitName(f * tiles + t, tiles), kLayers[l]));
        if (!part || part->width != r.z - r.x || part->height != r.w - r.y ||
            part->channels != whole[l].channels) {
          problems.push_back(unitName(f * tiles + t, tiles) + ": unreadable " + kLayers[l] + " part");
          fs::remove(recordPath(dir, unitName(f * tiles + t, tiles)));
          ok = false;
          break;
        }
        for (int y = 0; y < part->height; ++y)
          std::memcpy(whole[l].at(r.x, r.y + y), part->at(0, y), size_t(part->width) * part->channels * 4);
      }
    }
    if (!ok) {
      ++missing;
      continue;
    }
    // The EXR first: a frame counts as assembled once its PFM (written last) exists.
    Status st = writeExr(framePath(dir, f, "exr"), renderExrLayers(whole[0], whole[1], whole[2]));
    if (st) st = writePfm(framePath(dir, f, "pfm"), whole[0]);
    if (!st) {
      problems.push_back(st.error().message);
      ++missing;
    }
  }
  return missing;
}

struct Counts {
  int done = 0, running = 0, pending = 0, failed = 0, frames = 0;
  std::vector<std::string> failures;  // "unit (frame, time): message"
};

Result<Counts> countUnits(const std::string& dir, const Manifest& m) {
  auto q = queued(m);
  if (!q) return q.error();
  std::map<int, std::string> inQueue = queuedUnits(m, *q);
  Counts c;
  for (int f = 0; f < m.frames(); ++f) c.frames += fs::exists(framePath(dir, f, "pfm")) ? 1 : 0;
  for (int u = 0; u < m.units(); ++u) {
    std::string name = unitName(u, m.tiles());
    if (unitDone(dir, name)) {
      ++c.done;
      continue;
    }
    auto it = inQueue.find(u);
    if (it != inQueue.end() && it->second == "RUNNING") {
      ++c.running;
    } else if (it != inQueue.end()) {
      ++c.pending;
    } else {
      ++c.failed;
      auto rec = readJson(failurePath(dir, name));
      char head[96];
      std::snprintf(head, sizeof head, "%s (frame %d, time %.6g s)", name.c_str(), u / m.tiles(),
                    m.time(u / m.tiles()));
      c.failures.push_back(
          std::string(head) +
          (rec ? " on node " + rec->value("node", std::string("?")) + ": " +
                     rec->value("message", std::string("failed"))
               : std::string(": not rendered (its task ended without it: cancelled or killed)")));
    }
  }
  return c;
}

// The first failures, one a line, and how many more.
void printFailures(std::FILE* to, const std::vector<std::string>& failures) {
  const size_t shown = std::min<size_t>(failures.size(), 10);
  for (size_t i = 0; i < shown; ++i) std::fprintf(to, "  failed %s\n", failures[i].c_str());
  if (failures.size() > shown) std::fprintf(to, "  ... and %zu more\n", failures.size() - shown);
}

std::vector<int> missingUnits(const std::string& dir, const Manifest& m) {
  std::vector<int> out;
  for (int u = 0; u < m.units(); ++u)
    if (!unitDone(dir, unitName(u, m.tiles()))) out.push_back(u);
  return out;
}

// ---- The commands.

struct SubmitArgs {
  std::string scene, dir;
  bool resume = false;
  int tiles = 1;
  int unitsPerTask = 0;
  std::string partition, account, timeLimit;
  int cpusPerTask = 1, gpusPerTask = 0;
  bool hold = false;
  std::string timeRange;
  double fps = 0.0;
  vk::ContextOptions context;
  RenderSettings settings;
  std::vector<std::string> knobs;
};

// Tiles of a width x height image: a grid of n rectangles (rows of equal height, columns of
// equal width, the remainder to the last).
std::vector<glm::ivec4> gridOf(int n, int width, int height) {
  int cols = std::max(1, static_cast<int>(std::floor(std::sqrt(double(n)))));
  while (n % cols != 0) --cols;
  int rows = n / cols;
  std::vector<glm::ivec4> out;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      out.push_back({width * c / cols, height * r / rows, width * (c + 1) / cols, height * (r + 1) / rows});
  return out;
}

int farmFail(const std::string& message, int rc = 1) {
  std::fprintf(stderr, "whitted: %s\n", message.c_str());
  return rc;
}

int submit(SubmitArgs& a) {
  if (a.resume) {
    if (a.dir.empty()) a.dir = a.scene;  // submit --resume DIR
    auto m = readManifest(a.dir);
    if (!m) return farmFail(m.error().message);
    auto q = queued(*m);
    if (!q) return farmFail(q.error().message);
    std::map<int, std::string> inQueue = queuedUnits(*m, *q);
    std::vector<int> todo;
    for (int u : missingUnits(a.dir, *m))
      if (!inQueue.count(u)) todo.push_back(u);
    if (todo.empty()) {
      std::printf("whitted farm: %s: nothing to resubmit (%zu unit(s) still queued)\n", a.dir.c_str(),
                  inQueue.size());
      return 0;
    }
    auto sub = submitUnits(*m, a.dir, todo, a.hold);
    if (!sub) return farmFail(sub.error().message);
    std::printf("whitted farm: resubmitted %zu unit(s): array job %s, assembling job %s\n", todo.size(),
                (*sub)["array"].get<std::string>().c_str(), (*sub)["assemble"].get<std::string>().c_str());
    return 0;
  }
  if (a.dir.empty()) return usageError("farm submit: --out DIR is required");
  if (a.fps > 0.0 && a.timeRange.empty()) return usageError("--fps needs --time-range START:END");
  std::vector<double> times{a.settings.scene.time};
  if (!a.timeRange.empty()) {
    auto r = parseTimeRange("--time-range", a.timeRange, a.fps);
    if (!r) return usageError(r.error().message);
    auto ft = frameTimes(*r);
    if (!ft) return usageError(ft.error().message);
    times = *ft;
  }
  // The scene as `render` loads it: its size, and that it loads at all.
  auto scene = loadSceneFor(a.scene, a.settings);
  if (!scene) return farmFail(scene.error().message);
  glm::ivec2 size = resolveSize(*scene, a.settings);
  if (a.tiles > size.x * size.y)
    return usageError("--tiles " + std::to_string(a.tiles) + ": more than the pixels");
  std::error_code ec;
  fs::create_directories(a.dir + "/parts", ec);
  fs::create_directories(a.dir + "/failed", ec);
  fs::create_directories(a.dir + "/logs", ec);
  if (ec) return farmFail(a.dir + ": cannot create the folder: " + ec.message());
  if (fs::exists(manifestPath(a.dir)))
    return farmFail(a.dir + ": already holds a farm (use farm submit --resume " + a.dir +
                    ", or another --out)");
  json doc;
  doc["format"] = kFormat;
  doc["whitted"] = fs::read_symlink("/proc/self/exe", ec).string();
  doc["scene"] = fs::absolute(a.scene).lexically_normal().string();
  std::vector<fs::path> files{fs::absolute(a.scene).lexically_normal()};
  referencedFiles(files[0], files);
  doc["files"] = json::array();
  for (const fs::path& f : files) {
    auto h = sha256File(f.string());
    if (!h) return farmFail(h.error().message);
    doc["files"].push_back({{"path", f.string()}, {"sha256", *h}});
  }
  doc["knobs"] = a.knobs;
  doc["width"] = size.x;
  doc["height"] = size.y;
  doc["frames"] = times;
  doc["tiles"] = json::array();
  for (const glm::ivec4& r : gridOf(a.tiles, size.x, size.y)) doc["tiles"].push_back({r.x, r.y, r.z, r.w});
  doc["validation"] = a.context.validation;
  doc["device"] = a.context.device;
  int units = static_cast<int>(times.size()) * a.tiles;
  // By default one task per core of the partition (sinfo's total): each task's start (process,
  // device, kernels) is paid once per core.
  int perTask = a.unitsPerTask;
  if (perTask == 0) {
    std::vector<std::string> cmd = {"sinfo", "-h", "-o", "%C"};
    if (!a.partition.empty()) cmd.push_back("--partition=" + a.partition);
    auto cpus = slurm(cmd);
    int total = 0;
    if (cpus) {
      size_t slash = cpus->rfind('/');
      total = std::atoi(cpus->c_str() + (slash == std::string::npos ? 0 : slash + 1));
    }
    int tasks = std::clamp(std::max(total, 1) / std::max(a.cpusPerTask, 1), 1, std::max(units, 1));
    perTask = (units + tasks - 1) / tasks;
  }
  doc["slurm"] = {{"partition", a.partition},       {"account", a.account},
                  {"time_limit", a.timeLimit},      {"cpus_per_task", a.cpusPerTask},
                  {"gpus_per_task", a.gpusPerTask}, {"units_per_task", perTask}};
  doc["submissions"] = json::array();
  Manifest m{doc};
  std::vector<int> all(static_cast<size_t>(units));
  for (int u = 0; u < units; ++u) all[size_t(u)] = u;
  auto sub = submitUnits(m, a.dir, all, a.hold);
  if (!sub) {
    if (m.doc["submissions"].empty()) fs::remove(manifestPath(a.dir), ec);  // a farm that never started
    return farmFail(sub.error().message);
  }
  std::printf("whitted farm: %s: %zu frame(s) x %d tile(s) = %d unit(s) in %zu task(s)\n", a.dir.c_str(),
              times.size(), a.tiles, units, (*sub)["tasks"].size());
  std::printf("array job %s\nassembling job %s\n", (*sub)["array"].get<std::string>().c_str(),
              (*sub)["assemble"].get<std::string>().c_str());
  return 0;
}

int status(const std::string& dir) {
  auto m = readManifest(dir);
  if (!m) return farmFail(m.error().message);
  auto c = countUnits(dir, *m);
  if (!c) return farmFail(c.error().message);
  std::printf("whitted farm: %s: frames %d/%d assembled; units: done %d, running %d, pending %d, failed %d\n",
              dir.c_str(), c->frames, m->frames(), c->done, c->running, c->pending, c->failed);
  printFailures(stdout, c->failures);
  return 0;
}

int wait(const std::string& dir, double timeout, int retries) {
  auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    auto m = readManifest(dir);
    if (!m) return farmFail(m.error().message);
    // Polling costs a look at the frames and at the queue; the parts are checked only once
    // nothing of the farm is queued any more.
    int frames = 0;
    for (int f = 0; f < m->frames(); ++f) frames += fs::exists(framePath(dir, f, "pfm")) ? 1 : 0;
    if (frames == m->frames()) {
      std::printf("whitted farm: %s: all %d frame(s) assembled\n", dir.c_str(), frames);
      return 0;
    }
    auto q = queued(*m);
    if (!q) return farmFail(q.error().message);
    if (q->empty()) {
      // Nothing of this farm is queued any more: assemble what is done (the assembling job may
      // have been dropped with a cancelled task), resubmit what is not, or give up.
      std::vector<std::string> problems;
      int missing = assembleFrames(dir, *m, problems);
      for (const std::string& p : problems) std::fprintf(stderr, "whitted farm: %s\n", p.c_str());
      if (missing == 0) continue;
      auto left = countUnits(dir, *m);
      if (!left) return farmFail(left.error().message);
      if (retries-- > 0 && left->failed > 0) {
        std::vector<int> todo = missingUnits(dir, *m);
        for (const std::string& f : left->failures)
          std::fprintf(stderr, "whitted farm: resubmitting %s\n", f.c_str());
        auto sub = submitUnits(*m, dir, todo, false);
        if (!sub) return farmFail(sub.error().message);
        continue;
      }
      std::fprintf(stderr, "whitted: farm %s: %d of %d frame(s) not assembled; %d unit(s) failed:\n",
                   dir.c_str(), m->frames() - left->frames, m->frames(), left->failed);
      printFailures(stderr, left->failures);
      return 1;
    }
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (timeout > 0.0 && s > timeout)
      return farmFail("farm " + dir + ": not done after " + std::to_string(int(timeout)) + " s (" +
                      std::to_string(frames) + " of " + std::to_string(m->frames()) + " frames assembled)");
    if (cancelRequested()) return 130;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
}

int assemble(const std::string& dir) {
  auto m = readManifest(dir);
  if (!m) return farmFail(m.error().message);
  std::vector<std::string> problems;
  int missing = assembleFrames(dir, *m, problems);
  for (const std::string& p : problems)
    std::fprintf(stderr, "whitted farm: %s (to be rendered again)\n", p.c_str());
  if (missing > 0)
    return farmFail("farm " + dir + ": " + std::to_string(missing) + " frame(s) not assembled");
  std::printf("whitted farm: %s: %d frame(s) assembled\n", dir.c_str(), m->frames());
  return 0;
}

}  // namespace

void addFarmCommand(CLI::App& app, Run& run) {
  CLI::App* farm = addCommandGroup(app, "farm", "renders spread over a Slurm cluster: submit, status, wait");
  auto a = std::make_shared<SubmitArgs>();
  CLI::App* sub =
      addCommand(*farm, "submit", "submit a render (a still in tiles, or a sequence) as a Slurm job array",
                 run, [a] { return submit(*a); });
  addSceneArg(*sub, a->scene);
  const char* g = "Farm";
  addFile(*sub, "--out", a->dir, "DIR", "the farm's folder, on a filesystem every node sees").group(g);
  addFlag(*sub, "--resume", a->resume, "submit only the units of DIR (given as SCENE or --out) not done yet")
      .group(g);
  addInt(*sub, "--tiles", a->tiles, 1, 4096, "rectangles per frame (render --region), a grid").group(g);
  addInt(*sub, "--units-per-task", a->unitsPerTask, 1, 1000000, "units one array task renders",
         "one task per core of the partition")
      .group(g);
  addFile(*sub, "--partition", a->partition, "NAME", "Slurm partition (sbatch --partition)").group(g);
  addFile(*sub, "--account", a->account, "NAME", "Slurm account (sbatch --account)").group(g);
  addFile(*sub, "--time-limit", a->timeLimit, "TIME", "Slurm time limit per task (sbatch --time)").group(g);
  addInt(*sub, "--cpus-per-task", a->cpusPerTask, 1, 4096, "cores per task (sbatch --cpus-per-task)")
      .group(g);
  addInt(*sub, "--gpus-per-task", a->gpusPerTask, 0, 64, "GPUs per task (sbatch --gres=gpu:N); 0: none")
      .group(g);
  addFlag(*sub, "--hold", a->hold, "submit held (scontrol release JOBID starts it)").group(g);
  addParsed(
      *sub, "--time-range", "START:END",
      [r = &a->timeRange](const std::string& v) {
        *r = v;
        return okStatus();
      },
      "the frames START + k/F < END (as render --time-range)")
      .group(g);
  addNumber(*sub, "--fps", a->fps, 1e-6, 1e6, "frames per second of --time-range", "none").group(g);
  addContextOptions(*sub, a->context);
  addKnobs(*sub, a->settings, kKnobAll, &a->knobs);

  auto dir = std::make_shared<std::string>();
  CLI::App* st = addCommand(*farm, "status", "counts of a farm's units: done, running, pending, failed", run,
                            [dir] { return status(*dir); });
  addPositional(*st, "DIR", *dir, "the farm's folder (farm submit --out)");
  auto waitArgs = std::make_shared<std::pair<double, int>>(0.0, 2);
  CLI::App* w =
      addCommand(*farm, "wait", "wait until every frame is assembled (exit 0), or name the units that failed",
                 run, [dir, waitArgs] { return wait(*dir, waitArgs->first, waitArgs->second); });
  addPositional(*w, "DIR", *dir, "the farm's folder (farm submit --out)");
  addNumber(*w, "--timeout", waitArgs->first, 0.0, 1e9, "give up after this many seconds (0: never)")
      .group(g);
  addInt(*w, "--retries", waitArgs->second, 0, 100,
         "times the units of tasks that ended without them (cancelled, killed) are submitted again")
      .group(g);
  auto unit = std::make_shared<std::pair<int, int>>(0, 0);
  CLI::App* ru = addCommand(*farm, "run-unit", "(what an array task runs) render a task's units into DIR",
                            run, [dir, unit] { return runUnits(*dir, unit->first, unit->second); });
  addPositional(*ru, "DIR", *dir, "the farm's folder");
  addInt(*ru, "--submission", unit->first, 0, 1000000, "the submission of the manifest").group(g);
  addInt(*ru, "--task", unit->second, 0, 100000000, "the array task").group(g);
  CLI::App* as = addCommand(*farm, "assemble", "(the dependent job) assemble the frames whose units are done",
                            run, [dir] { return assemble(*dir); });
  addPositional(*as, "DIR", *dir, "the farm's folder");
}

}  // namespace whitted::app
