#!/usr/bin/env bash
# Kernel build time per bird on the GPU backend (README "Kernel build"): each bird's cruise scene
# benchmarked at population 16 once with Mesa's shader cache disabled ("cold"), then twice with
# it on ("cached"; a cold run writes no cache, so the first cached run of a bird not built
# before still compiles), first as wingfarm builds it (naga's run-time checks dropped where
# src/farm/gpu/checks.rs proves them unneeded), then with `WINGFARM_SHADER_CHECKS=on`. Prints the
# total wall time, the load, and `bench`'s kernel-build split.
#
#   bash benches/kernel_build.sh     # needs target/release/wingfarm and a Vulkan adapter
#   BIRDS="eagle" CHECKS="proven" bash benches/kernel_build.sh    # a subset
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=target/release/wingfarm
for checks in ${CHECKS:-proven on}; do
    for bird in ${BIRDS:-eagle raven sparrow}; do
        for mode in cold cached cached; do
            if [ "$mode" = cold ]; then export MESA_SHADER_CACHE_DISABLE=true; else unset MESA_SHADER_CACHE_DISABLE; fi
            start=$(date +%s.%N)
            out=$(WINGFARM_SHADER_CHECKS=$checks "$bin" bench --scene "scenes/flights/${bird}_cruise.toml" --backend gpu --population 16 2>&1)
            end=$(date +%s.%N)
            echo "checks $checks, $bird $mode: $(awk "BEGIN { printf \"%.1f\", $end - $start }") s total, load $(cut -d' ' -f1 /proc/loadavg)"
            echo "$out" | grep "kernel build:"
        done
    done
done
