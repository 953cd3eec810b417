#!/usr/bin/env bash
# Builds scripts/compile_cost.cpp against the engine library of a build
# folder and runs it: per pipeline of a scene's formula, the time of glslang,
# of vkCreateComputePipelines and of the first dispatch (LLVM), with Mesa's
# disk cache off so the last is measured. docs/platform.md has the figures.
#
#   scripts/compile_cost.sh [BUILD-DIR] SCENE.toml|MODEL.vm|FORMULA-FILE [--eval] [--only S] [--skip S] [--spp 1|2]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build
if [[ $# -gt 0 && -d $1 ]]; then build=$(cd "$1" && pwd); shift; fi
exe=$build/compile_cost
if [[ ! -x $exe || $exe -ot $build/libbeamcast_engine.a || $exe -ot $root/scripts/compile_cost.cpp ]]; then
  lib=/usr/lib/x86_64-linux-gnu
  c++ -std=c++20 -O2 -DGLM_FORCE_RADIANS -I"$root/engine" -I"$root" "$root/scripts/compile_cost.cpp" -o "$exe" \
    "$build/libbeamcast_engine.a" -lvulkan -ltomlplusplus "$lib/libSPIRV.a" "$lib/libglslang.a" \
    "$lib/libMachineIndependent.a" "$lib/libOGLCompiler.a" "$lib/libOSDependent.a" "$lib/libGenericCodeGen.a" \
    -lSPIRV-Tools-opt -lSPIRV-Tools -lSPIRV-Tools-link "$lib/libglslang-default-resource-limits.a" -ldl -pthread
fi
MESA_SHADER_CACHE_DISABLE=true exec "$exe" "$@"
