#!/usr/bin/env python3
"""Markdown table of one run of the benchmark log (no third-party packages).

usage: tools/bench_table.py [--run ID] [LOG]  > table.md
LOG is docs/bench/log.jsonl unless given (tools/bench_log.py), the run the last one appended
unless --run names one (`tools/bench_log.py runs` lists them).
Columns: the BVH statistics, whitted Mrays/s per ray kind, Embree single-ray (and 8-wide
packet, primary) Mrays/s, the ratio whitted / Embree single rays, agreement, frame time.
"""
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_log  # noqa: E402


def main():
    args = sys.argv[1:]
    run = None
    if args[:1] == ["--run"] and len(args) >= 2:
        run, args = args[1], args[2:]
    if len(args) > 1:
        sys.exit(__doc__.strip().splitlines()[2])
    rows = bench_log.rows(args[0] if args else bench_log.LOG, run)
    print("| scene | prims | build ms | SAH | depth | nodes+prims MiB | primary | shadow | "
          "secondary | diffuse | Embree-1 primary | Embree-1 shadow | Embree-1 secondary | "
          "Embree-1 diffuse | Embree-8 primary | ratio prim / shad / sec / diff | agreement | "
          "frame ms |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|")
    for r in rows:
        mib = (r["node_bytes"] + r["prim_bytes"]) / 1048576.0
        ratios = " / ".join(f'{r.get("ratio_" + k, 0):.2f}'
                            for k in ("primary", "shadow", "secondary", "diffuse"))
        print(f'| {r["scene"]} | {r["primitives"]:,} | {r["build_ms"]:.1f} | {r["sah_cost"]:.1f} | '
              f'{r["depth"]} | {mib:.2f} | {r["primary_mrays"]:.2f} | {r["shadow_mrays"]:.2f} | '
              f'{r["secondary_mrays"]:.2f} | {r["diffuse_mrays"]:.2f} | '
              f'{r.get("embree_primary_mrays", 0):.2f} | {r.get("embree_shadow_mrays", 0):.2f} | '
              f'{r.get("embree_secondary_mrays", 0):.2f} | {r.get("embree_diffuse_mrays", 0):.2f} | '
              f'{r.get("embree_packet_primary_mrays", 0):.2f} | {ratios} | '
              f'{100 * r.get("agreement", r["agreement_ref_primary"]):.3f} % | {r["frame_ms"]:.0f} |')
    for k in ("primary", "shadow"):
        vals = [r["ratio_" + k] for r in rows if "ratio_" + k in r and r[k + "_rays"] > 0]
        if vals:
            print(f"\n{k}: ratio whitted / Embree single rays, median over scenes "
                  f"{statistics.median(vals):.3f}, minimum {min(vals):.3f}")


if __name__ == "__main__":
    main()
