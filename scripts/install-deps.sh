#!/usr/bin/env bash
# Installs the Debian packages depal builds with. Idempotent; silent when everything is present.
set -euo pipefail
pkgs=(build-essential cmake pkg-config libeigen3-dev nlohmann-json3-dev libcli11-dev libasio-dev
      liblzf-dev libsqlite3-dev libpng-dev zlib1g-dev libgtest-dev libgmock-dev libbenchmark-dev)
if [ "${1:-}" = "--fuzz" ]; then pkgs+=(clang libclang-rt-14-dev); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
