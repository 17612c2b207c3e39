#!/usr/bin/env bash
# System libraries for MuJoCo's offscreen rendering in software on Debian/Ubuntu: Mesa's EGL
# (libegl1, libopengl0, libgl1-mesa-dri) and OSMesa (libosmesa6). Installs only what is missing;
# does nothing where apt-get does not exist (then install the equivalents by hand).
set -euo pipefail
packages="libegl1 libopengl0 libgl1-mesa-dri libosmesa6"
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install-system-deps: no apt-get; make sure EGL or OSMesa is installed for rendering" >&2
  exit 0
fi
missing=""
for p in $packages; do
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends $missing
