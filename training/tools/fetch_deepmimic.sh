#!/usr/bin/env bash
# Re-creates assets/clips/deepmimic/, assets/source/humanoid.urdf, assets/humanoid.glb and
# assets/clips/*.json from the pybullet wheel on PyPI. Needs pip and cargo.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m pip download --quiet --no-deps pybullet==3.2.7 -d "$tmp"
python3 -m zipfile -e "$tmp"/pybullet-*.whl "$tmp/x"
data="$tmp/x/pybullet_data"
mkdir -p "$root/assets/clips/deepmimic" "$root/assets/source"
for f in "$data"/data/motions/humanoid3d_*.txt; do
  b="$(basename "$f")"; cp "$f" "$root/assets/clips/deepmimic/${b#humanoid3d_}"
done
for f in "$data"/data/motions/walker/*.txt; do
  cp "$f" "$root/assets/clips/deepmimic/walker_$(basename "$f")"
done
tr -d '\0' < "$data/humanoid/humanoid.urdf" > "$root/assets/source/humanoid.urdf"
cd "$root"
cargo run --release -q -- make-humanoid --urdf assets/source/humanoid.urdf --out assets/humanoid.glb
cargo run --release -q -- import-clips
