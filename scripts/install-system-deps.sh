#!/usr/bin/env bash
# System libraries for MuJoCo's offscreen rendering in software on Debian/Ubuntu: Mesa's EGL
# (libegl1, libopengl0, libgl1-mesa-dri) and OSMesa (libosmesa6). Installs only what is missing,
# saying what, and which installed packages apt-get upgrades for them (Mesa's packages go at one
# version); does nothing where apt-get does not exist (then install the equivalents by hand).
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
echo "install-system-deps: installing the missing${missing}" >&2
$sudo apt-get update -q
# The Mesa packages depend on each other at one version: installing a missing one can upgrade
# those already installed to it. Say which, before apt-get does it.
upgrades=$(apt-get install -s --no-install-recommends $missing 2>/dev/null |
  awk '/^Inst [^ ]+ \[/ {printf " %s", $2}')
if [ -n "$upgrades" ]; then
  echo "install-system-deps: apt-get also upgrades, to the versions those need, the installed${upgrades}" >&2
fi
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends $missing
