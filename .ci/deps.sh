#!/usr/bin/env bash
# Installs the Debian packages Hydroplan needs beyond the Rust toolchain, if any are missing:
# libudev (gamepads through gilrs), wayland/xkbcommon headers (winit), and for running the real
# window headless: Xvfb and Mesa's software Vulkan driver (lavapipe).
set -euo pipefail
pkgs=(pkg-config libudev-dev libwayland-dev libxkbcommon-dev xvfb xauth mesa-vulkan-drivers libvulkan1)
missing=()
for p in "${pkgs[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "installing: ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
