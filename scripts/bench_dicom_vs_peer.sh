#!/usr/bin/env bash
# Reads the same 512-slice CT series (512 x 512 int16 per slice) with our read_dicom_series and
# with GDCM's plain gdcm::ImageReader loop, and prints both medians and their ratio.
#
#   scripts/bench_dicom_vs_peer.sh [BUILD_DIR]      (default: build; needs build/tests/dicom_read_bench)
#
# Environment: BIG_DIR (default /tmp/peers_big, as the peers' run_all.sh), REPS (default 5),
# PEERS_DIR (default ../shared/peers next to the repository), PEERS_BUILD (default
# /tmp/peers-build), PY (default /usr/bin/python3: Debian's, where python3-numpy lives).
#
# Data: the peers' phantom (gen_phantom.py --n 512). Its DICOM series needs pydicom; where pydicom
# is missing, the raw phantom is written as a series by our own writer (GDCM) instead, and both
# readers read that. Two GDCM loops are reported when they can run: the peers' `dicom_read`
# (needs libvtkgdcm-dev; without it the peer prints "built_without_gdcm") and
# BM_GdcmImageReaderLoop512, the same loop inside dicom_read_bench, in the same process as ours.
set -euo pipefail

HERE="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-$HERE/build}"
BIG_DIR="${BIG_DIR:-/tmp/peers_big}"
REPS="${REPS:-5}"
PEERS_DIR="${PEERS_DIR:-$HERE/../shared/peers}"
PEERS_BUILD="${PEERS_BUILD:-/tmp/peers-build}"
PY="${PY:-/usr/bin/python3}"
BENCH="$BUILD/tests/dicom_read_bench"
RAW="$BIG_DIR/phantom_512.raw"

note() { echo "bench_dicom_vs_peer: $*" >&2; }
[ -x "$BENCH" ] || { note "$BENCH missing: build it (cmake --build $BUILD --target dicom_read_bench)"; exit 1; }

count_dcm() { find "$1" -maxdepth 1 -name '*.dcm' 2>/dev/null | wc -l; }

# 1. The phantom (raw + JSON; the DICOM series too when pydicom is there).
if [ ! -f "$RAW" ]; then
    note "generating the 512^3 phantom in $BIG_DIR"
    "$PY" "$PEERS_DIR/scripts/gen_phantom.py" --n 512 --out "$BIG_DIR" --dicom >&2 ||
        "$PY" "$PEERS_DIR/scripts/gen_phantom.py" --n 512 --out "$BIG_DIR" >&2
fi
SERIES="$BIG_DIR/phantom_512_dicom"
if [ "$(count_dcm "$SERIES")" -ne 512 ]; then
    SERIES="$BIG_DIR/phantom_512_dicom_crownprep"
    note "no 512-file series from pydicom; using $SERIES (written from the raw phantom by our writer)"
fi

# 2. Ours, and the GDCM loop in the same process (writes $SERIES first if needed).
OUT_JSON="$(mktemp /tmp/dicom_bench.XXXXXX.json)"
CROWNPREP_DICOM_DIR="$SERIES" CROWNPREP_PHANTOM_RAW="$RAW" "$BENCH" \
    --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
    --benchmark_out="$OUT_JSON" --benchmark_out_format=json >&2

# 3. The peers' dicom_read, built once.
PEER="$PEERS_BUILD/dicom_read"
if [ ! -x "$PEER" ]; then
    note "building the peers' dicom_read in $PEERS_BUILD"
    cmake -S "$PEERS_DIR" -B "$PEERS_BUILD" -DCMAKE_BUILD_TYPE=Release >&2
    cmake --build "$PEERS_BUILD" --target dicom_read -j1 >&2
fi
PEER_LINES="$(PEERS_REPS="$REPS" "$PEER" "$SERIES" "$RAW" 2>/dev/null | grep -E 'peer=(gdcm|raw_fread)' || true)"
echo "$PEER_LINES" >&2

# 4. Medians and ratios.
"$PY" - "$OUT_JSON" "$PEER_LINES" "$SERIES" <<'EOF'
import json, re, sys
runs = json.load(open(sys.argv[1]))["benchmarks"]
med = {b["run_name"]: b["real_time"] for b in runs if b.get("aggregate_name") == "median"}
peer = {}
for line in sys.argv[2].splitlines():
    m = re.search(r"peer=(\S+) n=\d+ ms=(\S+)", line)
    if m:
        peer[m.group(1)] = float(m.group(2))
gdcm_here = med.get("BM_GdcmImageReaderLoop512/real_time")
print(f"series: {sys.argv[3]} (512 files of 512 x 512 int16)")
for name, ms in sorted(med.items()):
    print(f"  {name:48s} median {ms:8.1f} ms")
for name, ms in sorted(peer.items()):
    print(f"  peers dicom_read {name:31s} median {ms:8.1f} ms" if ms == ms else
          f"  peers dicom_read {name:31s} not run (built without GDCM readers)")
for threads in ("1", "0"):
    ours = med.get(f"BM_ReadDicomSeries512/threads:{threads}/real_time")
    label = "1 thread" if threads == "1" else "all threads"
    if ours and gdcm_here:
        print(f"  ratio ours ({label}) / gdcm::ImageReader loop (same process): {ours / gdcm_here:.2f}")
    p = peer.get("gdcm_imagereader")
    if ours and p and p == p:
        print(f"  ratio ours ({label}) / peers' gdcm::ImageReader loop: {ours / p:.2f}")
EOF
rm -f "$OUT_JSON"
