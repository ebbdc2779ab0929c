#!/usr/bin/env bash
# A guard on kernel code growth: the SPIR-V instruction counts of the kernel modules and their
# main variants, as this build compiled them, are within 10 % of the record
# docs/spirv_instructions.txt (tools/spirv-sizes.py; `tools/spirv-sizes.py --write BUILD`
# records new counts, in the change that grows a kernel).
set -u
build="$(cd "$(dirname "$1")" && pwd)"; root="$2"
python3 "$root/tools/spirv-sizes.py" "$build"
