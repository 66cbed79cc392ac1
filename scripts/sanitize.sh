#!/usr/bin/env bash
# The whole headless test suite under AddressSanitizer + UndefinedBehaviorSanitizer (issue 13).
#
#   scripts/sanitize.sh [-j N] [--build-only | --test-only] [--gui] [-- extra ctest args]
#
# Builds the "asan" preset (RelWithDebInfo, CROWNPREP_SANITIZE=ON) into build-asan and runs every
# CTest test there, the sample-generating fixtures included: leaks detected (LeakSanitizer), the
# first UBSan finding fatal, suppressions only for third-party code (tests/lsan.supp,
# tests/ubsan.supp, each entry with its reason). Prints the build and test times at the end.
# --gui also builds the window and runs its script tests under ASan with Mesa's software GL in
# xvfb-run (needs the GUI packages and xvfb).
#
# The debug info is -g1 (file:line in every report, no variable info) at -O1: the sanitizers'
# reports are as useful and a cold build is much cheaper than at -O2 -g.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
jobs=2
build=1
test=1
gui=OFF
ctest_extra=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        -j) jobs=$2; shift 2 ;;
        --build-only) test=0; shift ;;
        --test-only) build=0; shift ;;
        --gui) gui=ON; shift ;;
        --) shift; ctest_extra=("$@"); break ;;
        -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
        *) echo "sanitize.sh: unknown argument '$1'" >&2; exit 1 ;;
    esac
done

dir=$root/build-asan
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)

t0=$(date +%s)
if [[ $build == 1 ]]; then
    cmake --preset asan -S "$root" -DCROWNPREP_BUILD_GUI=$gui \
        "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
        "${launcher[@]}" >/dev/null
    nice -n 10 cmake --build "$dir" -j "$jobs"
fi
t1=$(date +%s)

status=0
if [[ $test == 1 ]]; then
    # halt_on_error: the first finding stops the test (and fails it) with its stack.
    asan_options="detect_leaks=1:abort_on_error=1:halt_on_error=1:strict_string_checks=1:check_initialization_order=1"
    export ASAN_OPTIONS=$asan_options
    export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$root/tests/ubsan.supp"
    export LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:print_suppressions=0"
    # The sanitizers make everything 2-5x slower: a generous per-test timeout.
    run_ctest() { (cd "$dir" && nice -n 10 "$@" --timeout 3000 --output-on-failure "${ctest_extra[@]}"); }
    if [[ $gui == ON ]]; then
        run_ctest ctest -j "$jobs" -LE '^gl$' || status=$?
        # The window's tests draw with Mesa's llvmpipe in a virtual X server. Mesa's driver is
        # dlopen()ed by libGLX and dlclose()d at exit, after which LeakSanitizer no longer sees
        # the driver's globals and reports the blocks they hold (2 x 56 bytes, frames in an
        # unmapped "<unknown module>", so no suppression can name them). Preloading the driver
        # keeps it mapped to the end: its blocks stay reachable and nothing is suppressed. The
        # preload is set inside xvfb-run (the X server is not instrumented), and then libasan is
        # not first in the initial library list, hence verify_asan_link_order=0.
        export LIBGL_ALWAYS_SOFTWARE=1
        driver=/usr/lib/$(gcc -print-multiarch)/dri/swrast_dri.so
        preload=()
        if [[ -f $driver ]]; then
            preload=(env "LD_PRELOAD=$driver" "ASAN_OPTIONS=$asan_options:verify_asan_link_order=0")
        else
            echo "sanitize.sh: $driver not found: Mesa's driver leaks may be reported" >&2
        fi
        run_ctest xvfb-run -a -s "-screen 0 1920x1080x24" "${preload[@]}" ctest -j "$jobs" -L '^gl$' \
            || status=$?
    else
        run_ctest ctest -j "$jobs" || status=$?
    fi
fi
t2=$(date +%s)

printf 'sanitize.sh: build %d s, tests %d s, total %d s (-j %s)%s\n' $((t1 - t0)) $((t2 - t1)) \
    $((t2 - t0)) "$jobs" "$([[ $status == 0 ]] || echo ", TESTS FAILED (ctest exit $status)")"
exit $status
