#!/bin/sh
# Fetches the test suite's pinned Vulkan driver, lavapipe from Mesa 25.0.7 (Debian
# bookworm-backports, the version Debian 13 ships), into target/lavapipe/ and nowhere else: the
# system's driver, apt sources and libraries are left as they are. The goldens were blessed on it
# (docs/testing.md, "The pinned driver").
#
#   sh scripts/lavapipe.sh           fetch it unless it is there; one line either way
#   sh scripts/lavapipe.sh --env     print the shell exports that select it (nothing if absent)
#
# Three packages, each checked against its SHA-256 from the archive's signed Packages index of
# 2026-12-25: mesa-vulkan-drivers (libvulkan_lvp.so) and the libdrm it was built against (newer
# than bookworm's). Its other libraries (libLLVM-15, libxcb, libwayland, ...) are bookworm's own,
# which mesa-vulkan-drivers from scripts/setup.sh brings. The folder appears whole or not at all:
# everything is unpacked into a temporary folder beside it, which is renamed into place last.
# When the download fails (no network, a package the archive no longer carries, a changed
# checksum), it says so in one line and exits 0: the suite then runs on the system's driver, and
# the goldens say which driver they were compared on (tessera::testing::golden_driver).
set -eu

VERSION=25.0.7-2~bpo12+1
MIRROR=${TESSERA_DEBIAN_MIRROR:-http://deb.debian.org/debian}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DEST="$ROOT/target/lavapipe/mesa-25.0.7"
ICD="$DEST/lvp_icd.x86_64.json"
LIBDIR="$DEST/usr/lib/x86_64-linux-gnu"

if [ "${1:-}" = "--env" ]; then
    if [ -f "$ICD" ]; then
        echo "export VK_DRIVER_FILES='$ICD' VK_ICD_FILENAMES='$ICD'"
        echo "export LD_LIBRARY_PATH='$LIBDIR'\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
    fi
    exit 0
fi

if [ -f "$ICD" ]; then
    echo "lavapipe: the pinned Mesa 25.0.7 lavapipe is in target/lavapipe"
    exit 0
fi

fail() {
    echo "lavapipe: cannot fetch the pinned Mesa $VERSION lavapipe ($1); the suite runs on the system's Vulkan driver, goldens at the other-driver tolerance (docs/testing.md)"
    rm -rf "$TMP"
    exit 0
}

mkdir -p "$ROOT/target/lavapipe"
TMP=$(mktemp -d "$ROOT/target/lavapipe/.fetch.XXXXXX")
[ "$(uname -m)" = "x86_64" ] || fail "it is packaged here for x86_64 only, this is $(uname -m)"
command -v dpkg-deb >/dev/null 2>&1 || fail "dpkg-deb is missing"
command -v curl >/dev/null 2>&1 || command -v wget >/dev/null 2>&1 || fail "neither curl nor wget is installed"

fetch() { # $1: pool path, $2: SHA-256
    f="$TMP/$(basename "$1")"
    if command -v curl >/dev/null 2>&1; then
        curl -fsS --retry 2 --max-time 300 -o "$f" "$MIRROR/$1" 2>/dev/null || fail "download of $MIRROR/$1 failed"
    else
        wget -q -T 300 -O "$f" "$MIRROR/$1" || fail "download of $MIRROR/$1 failed"
    fi
    echo "$2  $f" | sha256sum -c --status || fail "$(basename "$1") does not match its pinned SHA-256"
    dpkg-deb -x "$f" "$TMP/root" || fail "$(basename "$1") does not unpack"
    rm -f "$f"
}

fetch pool/main/m/mesa/mesa-vulkan-drivers_25.0.7-2~bpo12+1_amd64.deb \
    3899f1800424c60a05df5d6913076a526ca8fdbabec43672cd397563d1ca3263
fetch pool/main/libd/libdrm/libdrm2_2.4.123-1~bpo12+1_amd64.deb \
    9cc2f341964286295124a32d3625edb76730500625e54a1e682761f883064d7b
fetch pool/main/libd/libdrm/libdrm-amdgpu1_2.4.123-1~bpo12+1_amd64.deb \
    334e2ae389af0e9cb607c2ccfbbf7ae9feb34131ff998550baeffeeae6cda296

[ -f "$TMP/root/usr/lib/x86_64-linux-gnu/libvulkan_lvp.so" ] || fail "the package holds no libvulkan_lvp.so"
# Only lavapipe and libdrm are kept: the package's GPU drivers are most of its 64 MB.
find "$TMP/root/usr/lib/x86_64-linux-gnu" -name 'libvulkan_*.so' ! -name libvulkan_lvp.so -delete
rm -rf "$TMP/root/usr/share"
# Only lavapipe's manifest, pointing at this folder (the package's own names /usr/lib).
cat > "$TMP/root/lvp_icd.x86_64.json" <<EOF
{
    "ICD": {
        "api_version": "1.4.305",
        "library_path": "$LIBDIR/libvulkan_lvp.so"
    },
    "file_format_version": "1.0.0"
}
EOF
rm -rf "$DEST"
mv "$TMP/root" "$DEST"
rm -rf "$TMP"
echo "lavapipe: fetched the pinned Mesa $VERSION lavapipe into target/lavapipe"
