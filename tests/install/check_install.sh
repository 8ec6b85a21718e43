#!/usr/bin/env bash
# Installs this build into a temporary prefix, builds tests/install/consumer against it with find_package(wiln)
# and runs it: the installed package is usable by another CMake project. Args: BUILD_DIR SOURCE_DIR.
set -euo pipefail
build=$1 src=$2
tmp=$(mktemp -d "${TMPDIR:-/tmp}/wiln_install_XXXXXX")
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
for f in bin/wiln include/wiln/core/point_cloud.hpp lib/cmake/wiln/wilnConfig.cmake share/wiln/config/wiln.yaml; do
  [[ -e "$tmp/prefix/$f" ]] || { echo "not installed: $f"; exit 1; }
done
generator=()
command -v ninja > /dev/null && generator=(-G Ninja)
cmake -S "$src/tests/install/consumer" -B "$tmp/consumer" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$tmp/prefix" > "$tmp/configure.log" || { cat "$tmp/configure.log"; exit 1; }
cmake --build "$tmp/consumer" > "$tmp/build.log" || { cat "$tmp/build.log"; exit 1; }
"$tmp/consumer/consumer" "$tmp/prefix/share/wiln/config/wiln.yaml"
"$tmp/prefix/bin/wiln" --version
