#!/usr/bin/env bash
# Debian/Ubuntu packages pybullet's EGL renderer needs on a headless machine
# (Mesa's llvmpipe renders on the CPU; a GPU machine uses its driver's EGL).
# Installs only what is missing; does nothing where apt-get is absent.
set -euo pipefail
PKGS="libegl1 libegl-mesa0 libgl1-mesa-dri libgles2"
command -v dpkg-query >/dev/null || exit 0
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
echo "installing EGL packages:$missing"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq $missing >/dev/null
