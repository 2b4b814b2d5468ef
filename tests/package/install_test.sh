#!/usr/bin/env bash
# texsal as an installed package: `cmake --install` into a fresh prefix, then examples/cpp built
# against it by find_package(texsal) with nothing from the source or build tree on its include or
# link path, the same program through pkg-config, the umbrella header alone, and no private header
# installed. Run by ctest (Package.InstallAndBuildTheExample):
#   tests/package/install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$(cd "$1" && pwd)"
src="$(cd "$2" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
spot="$src/data/samples/spot/spot_textured.obj"

cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
cp -r "$src/examples/cpp" "$tmp/example-src"
cmake -S "$tmp/example-src" -B "$tmp/example" -DCMAKE_PREFIX_PATH="$tmp/prefix" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
cmake --build "$tmp/example" >/dev/null
for f in "$tmp/example/compile_commands.json" "$tmp/example/CMakeFiles/saliency_summary.dir/link.txt"; do
  if grep -n -e "$build" -e "$src/" "$f"; then
    echo "install_test: $f names the build or source tree (above): the package is not standalone" >&2
    exit 1
  fi
done
out="$("$tmp/example/saliency_summary" "$spot")"
echo "cmake package: $out"
[[ "$out" == *": 5856 faces, "* ]] || { echo "install_test: unexpected output" >&2; exit 1; }

export PKG_CONFIG_PATH="$tmp/prefix/lib/pkgconfig"
# shellcheck disable=SC2046
g++ -O1 "$tmp/example-src/saliency_summary.cpp" $(pkg-config --cflags --libs texsal) -o "$tmp/pc"
out_pc="$("$tmp/pc" "$spot")"
echo "pkg-config:    $out_pc"
[[ "$out_pc" == "$out" ]] || { echo "install_test: the two builds disagree" >&2; exit 1; }

printf '#include <texsal/texsal.h>\nstatic_assert(TEXSAL_VERSION_NUMBER >= 100, "version");\n' |
  g++ -fsyntax-only -x c++ - $(pkg-config --cflags texsal)
for private in simplify/quadric.h simplify/bvh.h render/viewer_assets.h nn/fast_inference.h; do
  if [[ -e "$tmp/prefix/include/texsal/$private" ]]; then
    echo "install_test: the private header $private was installed" >&2
    exit 1
  fi
done
[[ -x "$tmp/prefix/bin/texsal" ]] || { echo "install_test: bin/texsal not installed" >&2; exit 1; }
echo "install_test: ok ($(find "$tmp/prefix/include/texsal" -name '*.h' | wc -l) headers installed)"
