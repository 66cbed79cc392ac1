#!/usr/bin/env bash
# crownprep's benchmarks beside the peer libraries (../shared/peers), same data, one run, one
# machine: iso-surface vs VTK FlyingEdges, ICP vs Open3D, heat geodesics vs CGAL Heat_method_3,
# Laplacian deformation vs CGAL Surface_mesh_deformation. Prints each peer's result line, ours,
# and a table of medians with the ratio peer / ours (> 1: crownprep is faster).
#
# Needs: the Release build with benchmarks (build/), the peers built in $PEERS_BUILD (cmake
# ../shared/peers; libvtk9-dev, libopen3d-dev, libcgal-dev from Debian, benchmark only), the peer
# meshes in $CROWNPREP_PEERS_DATA (gen_meshes.py) and the phantom in $CROWNPREP_PHANTOM_DIR
# (gen_phantom.py). Usage: scripts/bench_vs_peers.sh [quick]   (quick: the small sizes only)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
PEERS_BUILD=${PEERS_BUILD:-/tmp/peers-build}
export CROWNPREP_PEERS_DATA=${CROWNPREP_PEERS_DATA:-/tmp/peers_icp}
export CROWNPREP_PHANTOM_DIR=${CROWNPREP_PHANTOM_DIR:-/tmp/phantom}
export PEERS_REPS=${PEERS_REPS:-5}
OUT=${OUT:-/tmp/bench-vs-peers}
MODE=${1:-full}
mkdir -p "$OUT"
: > "$OUT/peers.txt"
D=$CROWNPREP_PEERS_DATA P=$CROWNPREP_PHANTOM_DIR

peer() {  # peer PROGRAM ARGS...
    if [ ! -x "$PEERS_BUILD/$1" ]; then echo "peer $1 not built in $PEERS_BUILD" >&2; return 0; fi
    "$PEERS_BUILD/$1" "${@:2}" | tee -a "$OUT/peers.txt"
}
ours() {  # ours BENCH FILTER TAG
    "$BUILD/tests/$1" --benchmark_filter="$2" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
        --benchmark_out="$OUT/$3.json" --benchmark_out_format=json
}

SIZES="50k 200k 500k"; ISO="256 512"
[ "$MODE" = quick ] && SIZES="50k" && ISO="256"
for n in $ISO; do
    peer mc_vtk "$P/phantom_$n.json" "$P/phantom_$n.raw"
done
ours iso_surface_bench "BM_IsoSurface/n:($(echo $ISO | tr ' ' '|'))/threads:2" iso
for s in $SIZES; do
    peer icp_open3d "$D/tooth_$s.stl" "$D/tooth_${s}_icp_src.ply" "$D/tooth_${s}_icp_gt.json"
done
ours icp_bench "icp_p2plane/peer_tooth_($(echo $SIZES | tr ' ' '|'))/" icp
for s in $SIZES; do
    peer geodesic_cgal "$D/tooth_$s.stl" 60000
done
ours geodesic_bench "BM_HeatPeerTooth(Query)?/($(echo $SIZES | tr -d k | tr ' ' '|'))$" geodesic
for s in $(echo $SIZES | sed 's/500k//'); do
    peer deform_cgal "$D/tooth_$s.stl" 10
done
ours laplacian_bench "laplacian_(create|solve)/peer_tooth_($(echo $SIZES | sed 's/ *500k//' | tr ' ' '|'))/" deform

/usr/bin/python3 - "$OUT" <<'PY'
import json, re, sys, pathlib
out = pathlib.Path(sys.argv[1])
peers = {}
for line in (out / "peers.txt").read_text().splitlines():
    m = dict(re.findall(r"(\w+)=(\S+)", line))
    if "step" in m and m.get("ms") not in (None, "nan"):
        peers[(m["step"], m["peer"], int(m["n"]))] = (float(m["ms"]), m.get("extra", ""))
ours = {}
for f in out.glob("*.json"):
    for b in json.loads(f.read_text())["benchmarks"]:
        if b.get("aggregate_name") == "median":
            ms = b["real_time"] * {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
            ours[b["run_name"]] = (ms, b)
def row(what, peer_key, our_name, peer_field=None):
    p = peers.get(peer_key)
    o = ours.get(our_name)
    if not p or not o:
        print(f"| {what} | {'-' if not p else '%.1f' % p[0]} | {'-' if not o else '%.1f' % o[0]} | - |")
        return
    pm = p[0]
    if peer_field:
        mm = re.search(peer_field + r"=([0-9.]+)", p[1])
        pm = float(mm.group(1)) if mm else float("nan")
    print(f"| {what} | {pm:.1f} | {o[0]:.1f} | {pm / o[0]:.2f} |")
print("\n| step | peer median ms | crownprep median ms | peer / crownprep |\n|---|---:|---:|---:|")
vox = {256: 16777216, 512: 134217728}
for n in (256, 512):
    row(f"iso-surface {n}^3 (VTK FlyingEdges, 2 threads)", ("marching_cubes", "vtk_flyingedges3d", vox[n]), f"BM_IsoSurface/n:{n}/threads:2/real_time")
verts = {"50k": 25352, "200k": 99848, "500k": 249698}
# ICP lines count source points (30 % of the vertices): match them by size order.
icp_keys = sorted((k for k in peers if k[0] == "icp" and k[1] == "open3d_p2plane"), key=lambda k: k[2])
for (s, n), key in zip(verts.items(), icp_keys):
    row(f"ICP point-to-plane tooth_{s} (Open3D)", key, f"icp_p2plane/peer_tooth_{s}/repeats:5/real_time")
for s, n in verts.items():
    row(f"heat geodesics precompute+query tooth_{s} (CGAL direct)", ("geodesic", "cgal_heat_direct", n), f"BM_HeatPeerTooth/{s[:-1]}")
    row(f"heat geodesics one more query tooth_{s} (CGAL direct)", ("geodesic", "cgal_heat_direct", n), f"BM_HeatPeerToothQuery/{s[:-1]}", "query_ms")
for s, n in list(verts.items())[:2]:
    row(f"Laplacian deformation create tooth_{s} (CGAL preprocess)", ("deform", "cgal_laplacian", n), f"laplacian_create/peer_tooth_{s}/repeats:5/real_time", "preprocess_ms")
    row(f"Laplacian deformation solve tooth_{s} (CGAL deform)", ("deform", "cgal_laplacian", n), f"laplacian_solve/peer_tooth_{s}/repeats:5/real_time", "deform_ms")
PY
