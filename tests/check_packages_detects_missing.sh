#!/usr/bin/env bash
# The package check must fail, naming the package, when the list lacks one the build uses
# (libnanoflann-dev: geometry/spatial/kd_tree.cpp includes nanoflann.hpp).
set -u
root=$1
build=$2
list=$(mktemp)
trap 'rm -f "$list"' EXIT
grep -v '^libnanoflann-dev$' "$root/scripts/debian-packages.txt" >"$list"
out=$("$root/scripts/check_debian_packages.sh" "$build" "$list" 2>&1)
rc=$?
if [ $rc -ne 1 ] || ! grep -q 'libnanoflann-dev' <<<"$out"; then
    echo "expected exit 1 naming libnanoflann-dev, got $rc:"
    echo "$out"
    exit 1
fi
echo "ok: $out"
