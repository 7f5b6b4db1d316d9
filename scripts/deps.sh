#!/usr/bin/env bash
# Installs the Debian packages rsmc needs; a quick no-op when all are present.
# (groff-base: the man page check; bsdutils: script(1), the pty of the
# progress-line test; libembree3-3: rsmc truth opens libembree3.so.3 with
# dlopen, so the runtime package is named, not only the -dev headers;
# xz-utils: the fuzz campaign corpus, tests/fuzz/campaign.)
set -euo pipefail
PKGS="build-essential pkg-config clang libclang-rt-14-dev \
 glslang-dev glslang-tools spirv-tools \
 libegl-dev libopengl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri \
 libvulkan-dev vulkan-tools mesa-vulkan-drivers vulkan-validationlayers \
 libassimp-dev libopenexr-dev libpng-dev libstb-dev libcjson-dev \
 libinih-dev libxxhash-dev libcmocka-dev libmeshoptimizer-dev libembree-dev libembree3-3 \
 chromium groff-base bsdutils ninja-build xz-utils"
missing=""
for p in $PKGS; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" != 0 ]; then
    echo "rsmc: missing Debian packages:$missing (run scripts/deps.sh as root)" >&2
    exit 2
fi
echo "rsmc: installing:$missing" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >/dev/null
apt-get install -y -qq --no-install-recommends $missing >/dev/null
