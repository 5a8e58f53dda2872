#!/usr/bin/env bash
# Idempotent set-up for a fresh Debian 12 machine: the Vulkan loader, lavapipe, the
# validation layer, the static shaderc/glslang/SPIRV-Tools archives shaderc-sys links, and
# Xvfb for the windowed demo's tests, and fontconfig/freetype with a font for the study
# tool's plots. Installs only what is missing.
set -euo pipefail

packages=(
  libvulkan1 mesa-vulkan-drivers vulkan-validationlayers vulkan-tools
  libshaderc-dev glslang-dev spirv-tools
  xvfb libx11-6 libx11-xcb1 libxcursor1 libxrandr2 libxi6 libxkbcommon-x11-0
  pkg-config libfontconfig1-dev libfreetype-dev fonts-dejavu-core
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: system packages present"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found; install a Rust toolchain (1.80 or newer) first" >&2
  exit 1
fi

for lib in shaderc_combined glslang SPIRV MachineIndependent OSDependent GenericCodeGen OGLCompiler SPIRV-Tools-opt SPIRV-Tools; do
  [ -f "/usr/lib/x86_64-linux-gnu/lib$lib.a" ] || { echo "setup: /usr/lib/x86_64-linux-gnu/lib$lib.a is missing" >&2; exit 1; }
done
echo "setup: done"
