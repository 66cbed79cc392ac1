#!/usr/bin/env bash
# Coverage-guided fuzzing of the readers with libFuzzer (clang, ASan + UBSan), fuzz/README.md.
#
#   scripts/fuzz.sh [SECONDS_PER_HARNESS] [HARNESS...]   (default: 60 s, every harness; 0: build only)
#
# Builds the harnesses in build-fuzz/ (clang++, -fsanitize=fuzzer,address,undefined; only the
# reader sources, not the whole library), then runs each for SECONDS with its seed folders (ours in
# fuzz/corpus/, the real and bad-input files of ../shared/data), -max_len, -rss_limit_mb=2048,
# -malloc_limit_mb=1024 (a single allocation above 1 GiB is a finding) and -timeout=10 (an input
# running longer is a hang). The corpus each run grows is kept in build-fuzz/corpus/HARNESS (the
# next run starts from it); findings are written to build-fuzz/findings/HARNESS/. Prints per
# harness: executions, coverage (cov: edges, ft: features), corpus size, findings.
# Environment: JOBS (build jobs, default 2), NICE (default 5), CXX (default clang++).
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
SECONDS_EACH=${1:-60}
shift || true
BUILD=$ROOT/build-fuzz
JOBS=${JOBS:-2}
NICE=${NICE:-5}
ALL="stl ply obj off gltf mesh_file nrrd nifti dicom case cli_json script"
HARNESSES=${*:-$ALL}

FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
if [[ ! -f $BUILD/build.ninja ]]; then
    cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DCMAKE_C_COMPILER="${CC:-clang}" -DCMAKE_CXX_COMPILER="${CXX:-clang++}" \
        -DCMAKE_CXX_FLAGS="$FLAGS" -DCMAKE_C_FLAGS="$FLAGS" \
        -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
        -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
        -DCROWNPREP_FUZZ_ENGINE=libfuzzer -DCROWNPREP_BUILD_GUI=OFF -DCROWNPREP_BUILD_TESTS=OFF \
        -DCROWNPREP_BUILD_BENCHMARKS=OFF \
        $(command -v ccache >/dev/null && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache) >/dev/null
fi
targets=""
for h in $HARNESSES; do targets+=" crownprep_fuzz_$h"; done
# shellcheck disable=SC2086
nice -n "$NICE" cmake --build "$BUILD" -j "$JOBS" --target $targets
((SECONDS_EACH > 0)) || exit 0  # 0: build only

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/fuzz/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
printf '%-10s %10s %8s %8s %8s %s\n' harness execs cov ft corpus findings
status=0
for h in $HARNESSES; do
    corpus=$BUILD/corpus/$h
    findings=$BUILD/findings/$h
    mkdir -p "$corpus" "$findings"
    seeds=()
    # libFuzzer takes folders only: single seed files are linked into one under build-fuzz/.
    single=$BUILD/seed_files/$h
    rm -rf "$single"
    while IFS= read -r s; do
        if [[ -d $s ]]; then
            seeds+=("$s")
        elif [[ -f $s ]]; then
            mkdir -p "$single" && ln -sf "$s" "$single/"
        fi
    done <"$BUILD/fuzz/$h.seeds"
    [[ -d $single ]] && seeds+=("$single")
    max_len=$(cat "$BUILD/fuzz/$h.max_len")
    log=$BUILD/findings/$h.log
    # The first folder receives the new inputs; the seed folders are only read.
    nice -n "$NICE" "$BUILD/fuzz/crownprep_fuzz_$h" "$corpus" "${seeds[@]}" \
        -max_total_time="$SECONDS_EACH" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
        -malloc_limit_mb=1024 -print_final_stats=1 -artifact_prefix="$findings/" \
        -close_fd_mask=1 >"$log" 2>&1 || status=1
    execs=$(grep -m1 'stat::number_of_executed_units' "$log" | awk '{print $2}' || true)
    last=$(grep -E '#[0-9]+.*cov:' "$log" | tail -1 || true)
    cov=$(sed -n 's/.*cov: \([0-9]*\).*/\1/p' <<<"$last")
    ft=$(sed -n 's/.*ft: \([0-9]*\).*/\1/p' <<<"$last")
    n=$(find "$corpus" -type f | wc -l)
    found=$(find "$findings" -type f | wc -l)
    printf '%-10s %10s %8s %8s %8s %s\n' "$h" "${execs:-?}" "${cov:-?}" "${ft:-?}" "$n" "$found"
    if ((found)); then
        grep -m3 -E 'ERROR|SUMMARY|Test unit written' "$log" | sed 's/^/    /' || true
    fi
done
exit $status
