#!/usr/bin/env bash
# `whitted bench` smoke test: a tiny image, one run, two scenes; every JSON line carries the
# documented fields (and the Embree ones when the binary was built with Embree).
set -u
whitted="$1"; root="$2"
out="$(mktemp)"; trap 'rm -f "$out" "$out.table"' EXIT
if ! "$whitted" bench "$root/scenes/default.json" "$root/scenes/glass.json" --width 32 --height 18 \
    --runs 1 --warmup 0 --frame-runs 1 --json "$out" >"$out.table" 2>&1; then
  echo "FAIL: whitted bench exited non-zero:"; cat "$out.table"; exit 1
fi
grep -q "primary" "$out.table" || { echo "FAIL: no table on stdout"; cat "$out.table"; exit 1; }
python3 - "$out" <<'PY' || exit 1
import json, sys
lines = [l for l in open(sys.argv[1]) if l.strip()]
if len(lines) != 2:
    sys.exit(f"FAIL: expected 2 JSON lines, got {len(lines)}")
need = ["scene", "width", "height", "primitives", "build_ms", "sah_cost", "depth", "node_bytes",
        "prim_bytes", "primary_mrays", "shadow_mrays", "secondary_mrays", "diffuse_mrays", "frame_ms"]
embree = ["embree_primary_mrays", "embree_shadow_mrays", "embree_secondary_mrays",
          "embree_diffuse_mrays", "embree_packet_primary_mrays", "agreement", "depth_agreement_primary",
          "depth_agreement_primary_by_tolerance", "depth_max_rel_diff_primary"]
for l in lines:
    d = json.loads(l)
    keys = need + (embree if "embree_version" in d else [])
    missing = [k for k in keys if k not in d]
    if missing:
        sys.exit(f"FAIL: {d.get('scene')}: missing {missing}")
    if d["width"] != 32 or d["height"] != 18:
        sys.exit(f"FAIL: size {d['width']}x{d['height']}")
    if not (d["primary_mrays"] > 0 and d["frame_ms"] > 0 and d["primary_rays"] == 32 * 18):
        sys.exit(f"FAIL: {d['scene']}: implausible figures {d}")
    if d.get("agreement", 1.0) < 0.999 or d["agreement_ref_primary"] < 0.999:
        sys.exit(f"FAIL: {d['scene']}: agreement below 99.9%")
    # The primary rays' depth against Embree's (at 1e-4 relative), and the shares growing with
    # the tolerance.
    if d.get("depth_agreement_primary", 1.0) < 0.999:
        sys.exit(f"FAIL: {d['scene']}: primary depth agrees with Embree's on {d['depth_agreement_primary']}")
    shares = list(d.get("depth_agreement_primary_by_tolerance", {}).values())
    if shares != sorted(shares) or (shares and shares[2] != d["depth_agreement_primary"]):
        sys.exit(f"FAIL: {d['scene']}: depth agreement by tolerance {shares}")
PY
# Usage errors.
"$whitted" bench >/dev/null 2>&1; [ $? -eq 2 ] || { echo "FAIL: bench without a scene is not a usage error"; exit 1; }
"$whitted" bench "$root/scenes/default.json" --runs 0 >/dev/null 2>&1
[ $? -eq 2 ] || { echo "FAIL: --runs 0 is not a usage error"; exit 1; }
exit 0
