// Runs a program with arguments (no shell) and collects what it prints: the farm's calls of
// Slurm's commands (sbatch, squeue, scontrol).
#pragma once

#include <string>
#include <vector>

#include "util/result.h"

namespace whitted {

struct ProcessResult {
  int exitCode = -1;   // the exit status, or 128 + the signal that ended it
  std::string output;  // stdout and stderr together
};

// Runs argv[0] (looked up on PATH) with the arguments; kills it after timeoutSeconds. An
// error only when it could not be started or timed out (a non-zero exit is a result).
Result<ProcessResult> runProcess(const std::vector<std::string>& argv, double timeoutSeconds = 60.0);

}  // namespace whitted
