#!/usr/bin/env bash
# One-stop set-up for a fresh Debian 12 machine.
#   scripts/bootstrap.sh run    install what is missing, build, open the app on the built-in sample
#   scripts/bootstrap.sh test   install what is missing, build, run the whole test suite
# Environment: BUILD_DIR (default build), JOBS (default nproc), CROWNPREP_NO_INSTALL=1 skips apt.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
mode=${1:-run}
build_dir=${BUILD_DIR:-build}
jobs=${JOBS:-$(nproc)}

install_packages() {
    mapfile -t pkgs < <(grep -vE '^\s*(#|$)' scripts/debian-packages.txt)
    missing=()
    for p in "${pkgs[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    if [ ${#missing[@]} -eq 0 ]; then
        echo "bootstrap: all ${#pkgs[@]} Debian packages present"
        return
    fi
    if [ "${CROWNPREP_NO_INSTALL:-0}" = 1 ]; then
        echo "bootstrap: missing packages: ${missing[*]}" >&2
        exit 1
    fi
    echo "bootstrap: installing ${missing[*]}"
    sudo_cmd=""
    [ "$(id -u)" -ne 0 ] && sudo_cmd=sudo
    $sudo_cmd apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

configure_and_build() {
    cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
        -DCROWNPREP_WARNINGS_AS_ERRORS="${CROWNPREP_WARNINGS_AS_ERRORS:-ON}" "$@"
    cmake --build "$build_dir" -j "$jobs"
}

install_packages
case "$mode" in
    run)
        configure_and_build
        if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
            echo "bootstrap: no display; running under xvfb-run (screenshots with F12)"
            exec xvfb-run -a -s "-screen 0 1600x1000x24" "$build_dir/app/crownprep"
        fi
        exec "$build_dir/app/crownprep"
        ;;
    test)
        configure_and_build
        # GL tests need a display: Xvfb + Mesa llvmpipe renders OpenGL 3.3 core on the CPU.
        cd "$build_dir"
        xvfb-run -a -s "-screen 0 1600x1000x24" ctest --output-on-failure -j "$jobs" --timeout 600
        ;;
    *)
        echo "usage: scripts/bootstrap.sh run|test" >&2
        exit 1
        ;;
esac
