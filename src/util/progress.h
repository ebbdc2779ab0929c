// Progress of the long steps before a render (loading a scene, building its BVH, uploading it)
// for whoever shows it: `render --progress` prints it, the viewer puts it in its window's title
// while a worker thread loads. One process-wide record of atomics: the steps report into it
// from any thread, an atomic add per chunk of work (the BVH builder's per 65,536 references).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>

namespace whitted::progress {

enum class Step : int { None, Load, Build, Upload };

struct Record {
  std::atomic<int> step{0};
  std::atomic<uint64_t> done{0}, total{0};
};
inline Record& record() {
  static Record r;
  return r;
}

// Starts `step` of `total` units (0: a step whose size is unknown until later).
inline void begin(Step step, uint64_t total) {
  Record& r = record();
  r.done = 0;
  r.total = total;
  r.step = static_cast<int>(step);
}
// Grows the current step's total (a loader that learns its size as it reads).
inline void addTotal(uint64_t units) { record().total += units; }
inline void advance(uint64_t units) { record().done += units; }
inline void set(uint64_t done) { record().done = done; }
inline void end() { record().step = static_cast<int>(Step::None); }

struct Snapshot {
  Step step = Step::None;
  double fraction = -1.0;  // in [0, 1]; -1 where the size is unknown
};
inline Snapshot snapshot() {
  Record& r = record();
  Snapshot s;
  s.step = static_cast<Step>(r.step.load());
  uint64_t total = r.total, done = r.done;
  if (total > 0) s.fraction = done >= total ? 1.0 : double(done) / double(total);
  return s;
}

inline const char* stepName(Step s) {
  switch (s) {
    case Step::Load: return "loading";
    case Step::Build: return "building the BVH";
    case Step::Upload: return "uploading";
    case Step::None: break;
  }
  return "";
}

// "loading 42 %" (or "loading" while the size is unknown); empty when no step runs.
inline std::string describe(const Snapshot& s) {
  if (s.step == Step::None) return "";
  char text[64];
  if (s.fraction >= 0.0)
    std::snprintf(text, sizeof text, "%s %d %%", stepName(s.step), static_cast<int>(s.fraction * 100.0));
  else std::snprintf(text, sizeof text, "%s", stepName(s.step));
  return text;
}

// Runs work() on this thread while another one calls show(text) every `period` with the
// progress, from the first period on (quick work shows nothing); show("") once at the end when
// anything was shown. The step work() began is ended with it.
template <class Work>
auto whileShowing(Work work, const std::function<void(const std::string&)>& show,
                  std::chrono::milliseconds period = std::chrono::milliseconds(250)) {
  std::atomic<bool> finished{false};
  std::thread shower([&] {
    bool shown = false;
    auto next = std::chrono::steady_clock::now() + period;
    while (!finished) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (finished || std::chrono::steady_clock::now() < next) continue;
      next += period;
      std::string text = describe(snapshot());
      if (text.empty()) continue;
      show(text);
      shown = true;
    }
    if (shown) show("");
  });
  struct Join {
    std::atomic<bool>& finished;
    std::thread& t;
    ~Join() {
      finished = true;
      t.join();
    }
  } join{finished, shower};
  auto result = work();
  end();
  return result;
}

}  // namespace whitted::progress
