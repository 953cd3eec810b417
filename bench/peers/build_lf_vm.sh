#!/bin/bash
# Builds bench/peers/lf_vm.cpp (libfive's heightmap on a .vm tape) into
# $PEERS_DIR/lf_vm, against the libfive that ../shared/peers/build.sh built
# there (default /tmp/peers). Never part of beamcast's build or CI: run it by
# hand once libfive is built; `beamcast bench --suite models --peers DIR`
# then runs libfive beside fidget.
set -euo pipefail
PEERS_DIR=${PEERS_DIR:-/tmp/peers}
src=$PEERS_DIR/libfive
lib=$src/build/libfive/src/libfive.so
[[ -f $lib ]] || { echo "no $lib: build libfive first (../shared/peers/build.sh libfive)" >&2; exit 1; }
here=$(cd "$(dirname "$0")" && pwd)
g++ -std=c++17 -O3 -march=native -DEIGEN_NO_DEBUG -DNDEBUG -I"$src/libfive/include" $(pkg-config --cflags eigen3) \
    "$here/lf_vm.cpp" -o "$PEERS_DIR/lf_vm" "$lib" -Wl,-rpath,"$src/build/libfive/src" -lpthread
echo "built $PEERS_DIR/lf_vm"
