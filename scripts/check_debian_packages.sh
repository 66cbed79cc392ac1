#!/usr/bin/env bash
# Does scripts/debian-packages.txt install everything the build used?
#   scripts/check_debian_packages.sh BUILD_DIR [PACKAGE_LIST]
# Collects the system headers the objects were compiled against (ninja's deps log, or the
# compiler's .d files) and the libraries on the link lines, asks dpkg which package owns each,
# and fails naming every owner that the list installs neither directly nor through its
# dependencies. A package installed by hand passes on the machine that has it and breaks a fresh
# one (CI ran green while the list lacked libnanoflann-dev).
# Exit 0: covered; 1: packages missing (listed); 2: usage or no build information.
set -u
build=${1:-}
list=${2:-$(dirname "$0")/debian-packages.txt}
if [ -z "$build" ] || [ ! -d "$build" ]; then
    echo "usage: $0 BUILD_DIR [PACKAGE_LIST]" >&2
    exit 2
fi
[ -f "$list" ] || { echo "$0: no package list at $list" >&2; exit 2; }
command -v dpkg >/dev/null || { echo "$0: dpkg not found (not a Debian system)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Every path under /usr the build read: headers from the dependency logs, libraries from the
# link commands (ninja) or link.txt files (make).
{
    if [ -f "$build/build.ninja" ] && command -v ninja >/dev/null; then
        ninja -C "$build" -t deps 2>/dev/null
        ninja -C "$build" -t commands 2>/dev/null | grep -E '(^| )-o [^ ]+ ' || true
    fi
    find "$build" -name '*.d' -type f -exec cat {} + 2>/dev/null
    find "$build" -name link.txt -type f -exec cat {} + 2>/dev/null
} | tr ' \\:' '\n\n\n' | grep -E '^/usr/(include|lib|share)/' | sort -u >"$work/paths"
if [ ! -s "$work/paths" ]; then
    echo "$0: no dependency information in $build: build it first" >&2
    exit 2
fi
# Symlinks (libfoo.so -> libfoo.so.3): dpkg knows the file it shipped.
while read -r p; do
    [ -e "$p" ] || continue
    echo "$p"
    readlink -f "$p"
done <"$work/paths" | sort -u >"$work/files"

# Owner package of each file ("pkg:arch: /path" lines; a path can have several owners).
xargs -r -d '\n' dpkg -S <"$work/files" 2>/dev/null >"$work/owned" || true
sed 's/: \/.*//' "$work/owned" | tr ',' '\n' | sed 's/^ *//; s/:[a-z0-9]*$//' | sort -u >"$work/owners"

# What the list installs: its packages and all they depend on (recursively).
grep -vE '^\s*(#|$)' "$list" | awk '{print $1}' | sort -u >"$work/listed"
# shellcheck disable=SC2046
apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks \
    --no-replaces --no-enhances $(cat "$work/listed") 2>/dev/null |
    sed -n 's/^ *\(Pre\)\{0,1\}Depends: //p; /^[a-z0-9]/p' | sed 's/[<>]//g; s/:[a-z0-9]*$//' |
    cat - "$work/listed" | sort -u >"$work/installed"

# The C library, the compiler and its runtime come with build-essential itself.
missing=$(comm -23 "$work/owners" "$work/installed" |
    grep -vE '^(libc6|libc6-dev|libgcc-[0-9]+-dev|libgcc-s1|libstdc\+\+-[0-9]+-dev|libstdc\+\+6|linux-libc-dev|libcrypt-dev|libcrypt1|gcc-[0-9]+|g\+\+-[0-9]+|cpp-[0-9]+)$' || true)
if [ -n "$missing" ]; then
    echo "The build used files from Debian packages that $list does not install:"
    for p in $missing; do
        example=$(grep -E "^$p(:[a-z0-9]+)?(, [^:]*)?: " "$work/owned" | head -1 | sed 's/^[^/]*//')
        echo "  $p   (e.g. $example)"
    done
    echo "Add them to $list."
    exit 1
fi
echo "check_debian_packages: $(wc -l <"$work/owners") packages own what the build used; $list installs all of them"
exit 0
