// Fault injection for tests: the WHITTED_FAULT environment variable makes chosen operations fail
// the way real hardware and file systems fail, so that every error path can be tested on a
// healthy machine. Unset (the normal case) it costs one getenv at the first query.
//
//   WHITTED_FAULT=FAULT[,FAULT...]  with FAULT one of
//     device-lost[:N]   every queue submission after the first N (default 2) succeeds on the
//                       device but reports VK_ERROR_DEVICE_LOST (vk::submitCommandBuffer)
//     device-oom[:MIB]  every device memory allocation of at least MIB MiB (default 0: all)
//                       fails with VK_ERROR_OUT_OF_DEVICE_MEMORY (vk::createBuffer)
//     host-memory:MIB   the host memory available reads as MIB MiB (compileGeometry's check
//                       before a BVH build)
//     write-enospc      writing an output file fails with ENOSPC after half of its bytes
//                       (writeFileAtomic), leaving a partial temporary file to clean up
//
// An unknown fault name is reported once on stderr and ignored.
#pragma once

#include <cstdint>

namespace whitted::fault {

// Called once per queue submission, after the device finished the work: true when the
// submission must be reported as a lost device.
bool deviceLostOnSubmit();
// True when a device memory allocation of `bytes` must fail as out of device memory.
bool deviceOutOfMemory(uint64_t bytes);
// True when the host memory available must read as `bytes` (which it then sets).
bool hostMemoryAvailable(uint64_t& bytes);
// True when writes of output files must fail with ENOSPC.
bool writeNoSpace();

}  // namespace whitted::fault
