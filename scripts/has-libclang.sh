#!/usr/bin/env bash
# Exit 0 if a libclang that bindgen (clang-sys) can load is installed, 1 otherwise.
# clang-sys loads libclang.so, libclang-<version>.so or their .so.<n> variants; Debian's libclang-cpp.so.<n>
# (installed by other LLVM packages) is a different library and does not count.
# Usage: has-libclang.sh [ROOT]   (ROOT prefixes the search paths; tests use a fake tree)
set -u
root="${1:-}"
shopt -s nullglob
for dir in "$root"/usr/lib/llvm-*/lib "$root"/usr/lib/x86_64-linux-gnu "$root"/usr/lib/aarch64-linux-gnu "$root"/usr/lib "$root"/usr/lib64; do
    for f in "$dir"/libclang.so "$dir"/libclang.so.[0-9]* "$dir"/libclang-[0-9]*.so "$dir"/libclang-[0-9]*.so.[0-9]*; do
        [ -e "$f" ] && exit 0
    done
done
exit 1
