#!/usr/bin/env bash
# install_example.sh SRC BUILD WORK CC: install qmb from BUILD into WORK,
# extract the README's example, build it with find_package(qmb) and with
# pkg-config, and run both.
set -euo pipefail
src=$1 build=$2 work=$3 cc=$4
rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >/dev/null

# the example between the README markers, without the code fence
awk '/<!-- example:begin -->/{on=1; next} /<!-- example:end -->/{on=0} on' "$src/README.md" |
  sed '/^```/d' > "$work/motion_module.c"
test -s "$work/motion_module.c"

mkdir -p "$work/consumer"
cp "$src/tests/install/consumer/CMakeLists.txt" "$work/consumer/"
cp "$work/motion_module.c" "$work/consumer/"
cmake -S "$work/consumer" -B "$work/consumer/build" -DCMAKE_PREFIX_PATH="$prefix" \
      -DCMAKE_C_COMPILER="$cc" >/dev/null
cmake --build "$work/consumer/build" >/dev/null
"$work/consumer/build/motion_module"

# pkg-config
libdir=$(ls -d "$prefix"/lib*/pkgconfig | head -n 1)
export PKG_CONFIG_PATH=$libdir
"$cc" -std=c11 -Wall -Wextra -Wpedantic -Werror "$work/motion_module.c" -o "$work/motion_module_pc" \
  $(pkg-config --cflags qmb) -I"$prefix/include/qmb/models" -L"$(dirname "$libdir")" -lqmb_model_nao \
  $(pkg-config --libs --static qmb)
"$work/motion_module_pc"
echo "install_example: find_package and pkg-config builds ran"
