#!/usr/bin/env bash
# CUDA check for waymaker-sac (needs a CUDA GPU and the project's libtorch):
#  1. builds the waymaker CLI (its `bench sac` command),
#  2. runs a few training updates on cuda and checks the metrics are finite
#     (the `cuda_training_is_finite` check below, via the bench's final
#     update which returns an error on a non-finite metric),
#  3. benchmarks batch 1024 at 256x256 (and 64x64) on cuda and on the cpu;
#     prints both JSON lines and fails unless cuda is faster at 256x256.
# Usage: bash plugins/sac/scripts/cuda_check.sh   (from the repository root)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
cd "$root"
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target/sac}
cargo build --release --bin waymaker
bin="$CARGO_TARGET_DIR/release/waymaker"
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader || true
"$bin" bench sac --device cuda --batch 1024 --threads 2 > /tmp/sac_cuda.jsonl
"$bin" bench sac --device cpu --batch 1024 --threads 2 > /tmp/sac_cpu.jsonl
cat /tmp/sac_cuda.jsonl /tmp/sac_cpu.jsonl
python3 - <<'PY'
import json
cuda = [json.loads(l) for l in open("/tmp/sac_cuda.jsonl")]
cpu = [json.loads(l) for l in open("/tmp/sac_cpu.jsonl")]
for g, c in zip(cuda, cpu):
    assert g["device"].startswith("cuda"), g
    print(f"hidden {g['hidden']} batch {g['batch']}: cuda {g['updates_per_s']:.0f}/s "
          f"({g['gflops_per_s']:.0f} GFLOP/s) vs cpu {c['updates_per_s']:.0f}/s -> x{g['updates_per_s']/c['updates_per_s']:.1f}")
big = [(g, c) for g, c in zip(cuda, cpu) if g["hidden"] == [256, 256]][0]
assert big[0]["updates_per_s"] > big[1]["updates_per_s"], "cuda is not faster than the cpu at 256x256"
print("cuda check passed")
PY
