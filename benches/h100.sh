#!/usr/bin/env bash
# The real-GPU check of the WGSL backend, for a session lent an NVIDIA GPU (under 5 minutes):
# lists the adapters and stops unless an NVIDIA Vulkan adapter appears, then builds,
# validates (f32 and f64) and times, and writes the card, the figures and the fraction of
# the card's FP32 peak they imply to $OUT/RESULTS-gpu-device.md (or benches/ without $OUT).
#
# FP32 peak by the static count of the f32 twin (benches/gpu_step.rs: 4520 flops per
# instance-step): H100 SXM 66.9 TFLOP/s, H100 PCIe 51.2, H200 66.9 (vendor figures, boost clock).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${OUT:-benches}"
log="$out/RESULTS-gpu-device.md"
cargo build --release --benches 2>&1 | tail -n 2
adapters="$(./target/release/drumdrive adapters)"
echo "$adapters"
if ! grep -qi nvidia <<<"$adapters"; then
    echo "no NVIDIA Vulkan adapter: stopping" >&2
    exit 3
fi
{
    echo "# WGSL backend on a real GPU ($(date -u +%F))"
    echo
    echo '```'
    echo "$adapters"
    nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv 2>/dev/null || true
    echo '```'
    for p in f32 f64; do
        echo
        echo "## validate --precision $p (scenarios/gpu-validate.toml, 256 instances)"
        echo '```'
        timeout 120 ./target/release/drumdrive validate scenarios/gpu-validate.toml --adapter nvidia --precision "$p" || true
        echo '```'
    done
    echo
    echo "## gpu_step (instance-steps/s; GFLOP/s by 4520 flops per instance-step)"
    # The bench takes the first hardware adapter. Fraction of the FP32 peak: GFLOP/s / 66 900.
    timeout 150 cargo bench --bench gpu_step 2>/dev/null | grep -E '^\|' |
        awk -F'|' 'NR <= 2 { print $0 " fraction of 66.9 TFLOP/s |"; next }
                   { g = $5 + 0; printf "%s %.4f |\n", $0, g / 66900 }' || true
    echo
    echo "## fatigue_cost (rainflow and tooth spectra as a fraction of the integration time)"
    timeout 150 cargo bench --bench fatigue_cost 2>/dev/null | grep -E '^\||steps per dispatch' || true
} | tee "$log"
echo "wrote $log"
