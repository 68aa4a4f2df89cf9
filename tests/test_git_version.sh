#!/bin/sh
# cmake/git_version.cmake on a scratch repository: the commit it records is the checkout's,
# "-dirty" only when the program's own source (CMakeLists.txt, cmake/, engine/, sweep/) has
# uncommitted changes, not when results or docs beside it do.
#   sh tests/test_git_version.sh SOURCE_DIR [CMAKE]
set -eu
src=$1
cmake=${2:-cmake}
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
cd "$d"
git init -q repo
cd repo
git config user.email test@example.invalid
git config user.name test
mkdir -p engine sweep cmake results docs
echo a > engine/a.cpp; echo b > sweep/b.cpp; echo r > results/r.h5; echo m > docs/m.md
echo "project(x)" > CMakeLists.txt
git add -A
git commit -q -m scratch
head=$(git rev-parse --short=12 HEAD)
stamp() { "$cmake" -DSRC="$d/repo" -DOUT="$d/v.hpp" -DVERSION=9.9 -P "$src/cmake/git_version.cmake"
          sed -n 's/#define VIBROSHEAR_GIT_COMMIT "\(.*\)"/\1/p' "$d/v.hpp"; }
check() { got=$(stamp); [ "$got" = "$2" ] || { echo "FAIL: $1: recorded '$got', expected '$2'" >&2; exit 1; }; echo "ok: $1: $got"; }
check "clean checkout" "$head"
echo r2 > results/r.h5; echo m2 > docs/m.md
check "results and docs changed" "$head"
echo untracked > engine/new.cpp
check "an untracked file in engine/" "$head"
echo a2 > engine/a.cpp
check "engine/ changed" "$head-dirty"
git checkout -q engine/a.cpp; echo b2 > sweep/b.cpp
check "sweep/ changed" "$head-dirty"
git checkout -q sweep/b.cpp; echo "project(y)" > CMakeLists.txt
check "CMakeLists.txt changed" "$head-dirty"
git checkout -q CMakeLists.txt
check "restored" "$head"
