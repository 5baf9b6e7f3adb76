#!/usr/bin/env bash
# Soak (issue 9; figures in docs/RELIABILITY.md): FRAMES frames (default 10000) of adaptive,
# exact mask, reuse inf, fallback off, each checked against the full recompute, with resident
# memory and wgpu's live GPU objects sampled. Exits non-zero on any differing pixel or growth.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run --release -p crepuscular --example soak -- --frames "${1:-10000}" "${@:2}"
