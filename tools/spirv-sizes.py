#!/usr/bin/env python3
"""A guard on kernel code growth: the SPIR-V instruction counts of the kernel modules
(shaders/*.comp, as the build compiles them into BUILD/spirv/NAME.spv) and of their main
variants against the record in docs/spirv_instructions.txt.

usage: tools/spirv-sizes.py [--write] BUILD_DIR

A module counts as glslang wrote it (every feature's code); a variant (VARIANTS) is the module
with some specialization constants set, frozen and the dead code removed by spirv-opt (the
Debian 12 one, from the spirv-tools package that also holds spirv-val), the other constants at
their defaults (every feature). Without --write, exits 1 when a count is more than 10 % above
its record, or when a count has no record or a record no count (tests/cli/spirv_growth.sh runs
it so); a count that fell is only reported. With --write, records the current counts: do that
in the change that makes a kernel larger, saying why in the commit.
"""
import argparse
import pathlib
import shutil
import struct
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
RECORD = ROOT / "docs" / "spirv_instructions.txt"
GROWTH = 0.10
HEADER = """# SPIR-V instructions of each kernel module (shaders/NAME.comp) as glslangValidator of
# Debian 12 compiles it (every feature's code), and of its main variants (NAME.VARIANT: some
# specialization constants frozen, dead code removed by spirv-opt; tools/spirv-sizes.py says
# which). The test cli.spirv_growth fails when a count grows by more than 10 % over this record;
# `tools/spirv-sizes.py --write build` records the counts of a build.
"""
# The main variants: (name, module, specialization constants "ID:VALUE ..."), as the renderer
# creates them; the constants not named keep their defaults (every feature, soft shadows, the
# paper's ambient).
VARIANTS = [
    ("render.inline", "render", ""),  # the megakernel's fresh samples
    ("render.resume", "render", "4:true"),  # its resume variant
    ("render.aov", "render", "6:true"),  # the AOV pass
    ("render.primary", "render", "8:true"),  # the primary pass
    ("wavefront_kernels.generate", "wavefront_kernels", "3:0"),
    ("wavefront_kernels.trace", "wavefront_kernels", "3:1"),
    ("wavefront_kernels.shade", "wavefront_kernels", "3:2"),
    ("wavefront_kernels.advance", "wavefront_kernels", "3:3"),
    ("wavefront_kernels.resolve", "wavefront_kernels", "3:4"),
    ("bench_trace.closest", "bench_trace", "1:0"),
    ("bench_trace.shadow", "bench_trace", "1:1"),
]
PASSES = ["--freeze-spec-const", "--fold-spec-const-op-composite", "--ccp", "--eliminate-dead-branches",
          "--merge-blocks", "--eliminate-dead-code-aggressive", "--eliminate-dead-functions"]


def specialised(spv, constants, tmp):
    """The instructions of SPV with CONSTANTS set and frozen and its dead code removed."""
    out = pathlib.Path(tmp) / "variant.spv"
    opt = shutil.which("spirv-opt")
    if not opt:
        sys.exit("spirv-sizes: spirv-opt is missing (Debian package spirv-tools)")
    args = [opt] + (["--set-spec-const-default-value", constants] if constants else []) + PASSES
    subprocess.run(args + [str(spv), "-o", str(out)], check=True)
    return instructions(out)


def instructions(path):
    """The number of instructions of a SPIR-V module: the words after the 5-word header, each
    instruction's first word holding its word count in the high 16 bits."""
    data = path.read_bytes()
    if len(data) < 20 or len(data) % 4:
        sys.exit(f"spirv-sizes: {path} is not a SPIR-V module")
    magic = struct.unpack_from("<I", data)[0]
    order = "<" if magic == 0x07230203 else ">"
    words = struct.unpack(f"{order}{len(data) // 4}I", data)
    if words[0] != 0x07230203:
        sys.exit(f"spirv-sizes: {path} has no SPIR-V magic number")
    count, i = 0, 5
    while i < len(words):
        n = words[i] >> 16
        if n == 0:
            sys.exit(f"spirv-sizes: {path}: an instruction of no words at word {i}")
        count, i = count + 1, i + n
    return count


def read_record():
    out = {}
    for line in RECORD.read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, n = line.split()
            out[name] = int(n)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help="record the counts of this build")
    parser.add_argument("build", help="the build directory (its spirv/ holds the modules)")
    opts = parser.parse_args()
    write = opts.write
    spirv = pathlib.Path(opts.build) / "spirv"
    names = sorted(p.stem for p in (ROOT / "shaders").glob("*.comp"))
    counts = {}
    for name in names:
        spv = spirv / f"{name}.spv"
        if not spv.exists():
            sys.exit(f"spirv-sizes: {spv} is missing (build the project first)")
        counts[name] = instructions(spv)
    with tempfile.TemporaryDirectory() as tmp:
        for name, module, constants in VARIANTS:
            if module not in counts:
                sys.exit(f"spirv-sizes: the variant {name} names no module shaders/{module}.comp")
            counts[name] = specialised(spirv / f"{module}.spv", constants, tmp)
    if write:
        RECORD.write_text(HEADER + "".join(f"{n} {c}\n" for n, c in counts.items()))
        print(f"spirv-sizes: {len(counts)} count(s) recorded in {RECORD.relative_to(ROOT)}")
        return
    record, fail = read_record(), []
    for name, n in counts.items():
        was = record.get(name)
        if was is None:
            fail.append(f"{name}: {n} instructions, no record")
        elif n > was * (1 + GROWTH):
            fail.append(f"{name}: {n} instructions, {100 * (n / was - 1):.1f} % more than the {was} recorded")
        elif n != was:
            print(f"spirv-sizes: {name}: {n} instructions ({100 * (n / was - 1):+.1f} % against {was})")
    fail += [f"{name}: recorded, but neither a module nor a variant any more" for name in record
             if name not in counts]
    if fail:
        print("spirv-sizes: kernel code grew past the record (tools/spirv-sizes.py --write BUILD records "
              "the new counts):\n  " + "\n  ".join(fail))
        sys.exit(1)
    print(f"spirv-sizes: {len(counts)} kernel modules and variants within 10 % of their record")


if __name__ == "__main__":
    main()
