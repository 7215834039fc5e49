#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks for jointfit, and nothing when all is there.
#   apt: emscripten, Eigen, GoogleTest, Chromium, the build tools and clang-14's sanitizer runtimes
#   npm: the locked front-end and test packages (npm ci)
# Arguments are further apt packages (scripts/bench.sh asks for python3-numpy, its reference).
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(cmake ninja-build g++ emscripten libeigen3-dev libgtest-dev chromium clang-14 libclang-rt-14-dev "$@")
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

# npm ci when node_modules is missing or was installed from another lock file.
lock_sum="$(sha1sum package-lock.json | cut -c1-40)"
if [ ! -d node_modules ] || [ "$(cat node_modules/.jointfit-lock 2>/dev/null)" != "$lock_sum" ]; then
  echo "setup: npm ci" >&2
  npm ci --no-audit --no-fund --loglevel=error >&2
  echo "$lock_sum" > node_modules/.jointfit-lock
fi
