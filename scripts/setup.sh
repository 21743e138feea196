#!/bin/sh
# Installs the system packages Tessera needs, and only those that are missing. Idempotent: a
# second run installs nothing. On Debian/Ubuntu it uses apt-get (as root, or through sudo); on
# other systems it prints what to install.
#
#   mesa-vulkan-drivers     lavapipe, the CPU Vulkan device (and Mesa's GPU drivers)
#   libvulkan1              the Vulkan loader
#   vulkan-validationlayers VK_LAYER_KHRONOS_validation, which every test runs under
#   libshaderc-dev          libshaderc_combined.a, linked statically by build.rs (shaderc crate)
#   glslang-dev             glslang's static archives, which libshaderc_combined.a leaves out
#   spirv-tools             SPIRV-Tools' static archives, likewise
#   curl                    fetches the pinned lavapipe (scripts/lavapipe.sh)
#   xvfb, xdotool           the X server the window tests run `tessera show` under, and real input
#   libx11-xcb1 libxkbcommon-x11-0 libxcursor1 libxrandr2 libxi6
#                           what winit loads at run time to open an X11 window
# Then scripts/lavapipe.sh fetches the suite's pinned driver (Mesa 25.0.7's lavapipe) into
# target/lavapipe, leaving the system's driver alone.
# With BENCH=1 it also installs the benchmarks' peers:
#   libnvtt-bin             nvcompress, the peer crates/tessera-cli/benches/{normalmap,toolkit}.rs
#                           measure against
#   blender python3-numpy   Cycles' bake, the peer crates/tessera-bake/benches/peer.rs measures
#                           against (numpy for Blender's Python); large, so never part of `make test`
set -eu

PKGS="mesa-vulkan-drivers libvulkan1 vulkan-validationlayers libshaderc-dev glslang-dev spirv-tools"
PKGS="$PKGS curl xvfb xdotool libx11-xcb1 libxkbcommon-x11-0 libxcursor1 libxrandr2 libxi6"
if [ "${BENCH:-0}" = "1" ]; then
    PKGS="$PKGS libnvtt-bin blender python3-numpy"
fi

if ! command -v dpkg-query >/dev/null 2>&1 || ! command -v apt-get >/dev/null 2>&1; then
    echo "setup: this is not a Debian-based system; install the equivalents of:"
    echo "  $PKGS"
    echo "  (a Vulkan 1.3 loader and driver, the Khronos validation layer, and static shaderc, glslang and SPIRV-Tools)"
    exit 0
fi

missing=""
for p in $PKGS; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
if [ -z "$missing" ]; then
    echo "setup: all system packages present"
    exec sh "$(dirname "$0")/lavapipe.sh"
fi

if [ "$(id -u)" -eq 0 ]; then
    SUDO=""
elif command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
else
    echo "setup: missing packages:$missing"
    echo "setup: run as root, or install them with: apt-get install$missing"
    exit 1
fi
echo "setup: installing$missing"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing
exec sh "$(dirname "$0")/lavapipe.sh"
