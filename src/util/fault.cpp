#include "util/fault.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace whitted::fault {

namespace {

struct Faults {
  bool deviceLost = false;
  uint64_t deviceLostAfter = 2;  // submissions that still succeed
  bool deviceOom = false;
  uint64_t deviceOomBytes = 0;  // smallest allocation that fails
  bool writeEnospc = false;
  bool hostMemory = false;
  uint64_t hostMemoryBytes = 0;
};

// Parses "NAME" or "NAME:NUMBER"; returns false (and leaves `number`) for a malformed number.
bool parseNumber(const std::string& text, uint64_t& number) {
  if (text.empty()) return true;
  char* end = nullptr;
  unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0') return false;
  number = v;
  return true;
}

Faults parse(const char* env) {
  Faults f;
  if (!env) return f;
  std::string all(env);
  size_t start = 0;
  while (start <= all.size()) {
    size_t comma = all.find(',', start);
    if (comma == std::string::npos) comma = all.size();
    std::string item = all.substr(start, comma - start);
    start = comma + 1;
    if (item.empty()) continue;
    size_t colon = item.find(':');
    std::string name = item.substr(0, colon);
    std::string arg = colon == std::string::npos ? "" : item.substr(colon + 1);
    bool ok = true;
    if (name == "device-lost") {
      f.deviceLost = true;
      ok = parseNumber(arg, f.deviceLostAfter);
    } else if (name == "device-oom") {
      f.deviceOom = true;
      uint64_t mib = 0;
      ok = parseNumber(arg, mib);
      f.deviceOomBytes = mib << 20;
    } else if (name == "host-memory" && !arg.empty()) {
      f.hostMemory = true;
      uint64_t mib = 0;
      ok = parseNumber(arg, mib);
      f.hostMemoryBytes = mib << 20;
    } else if (name == "write-enospc" && arg.empty()) {
      f.writeEnospc = true;
    } else {
      ok = false;
    }
    if (!ok) std::fprintf(stderr, "whitted: WHITTED_FAULT: ignoring unknown fault '%s'\n", item.c_str());
  }
  return f;
}

const Faults& faults() {
  static const Faults f = parse(std::getenv("WHITTED_FAULT"));
  return f;
}

std::atomic<uint64_t> gSubmissions{0};

}  // namespace

bool deviceLostOnSubmit() {
  const Faults& f = faults();
  if (!f.deviceLost) return false;
  return gSubmissions.fetch_add(1) >= f.deviceLostAfter;
}

bool hostMemoryAvailable(uint64_t& bytes) {
  const Faults& f = faults();
  if (f.hostMemory) bytes = f.hostMemoryBytes;
  return f.hostMemory;
}

bool deviceOutOfMemory(uint64_t bytes) {
  const Faults& f = faults();
  return f.deviceOom && bytes >= f.deviceOomBytes;
}

bool writeNoSpace() { return faults().writeEnospc; }

}  // namespace whitted::fault
