#!/usr/bin/env bash
# Puts the ONNX Runtime shared library (from the PyPI wheel onnxruntime==1.31.1, the version ort
# rc.15's API 31 expects) into .ort/ at the repository root, where physdiff looks for it.
# Uses pip (a registry client); nothing is fetched from a hard-coded address.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
[ -f "$root/.ort/libonnxruntime.so.1.31.1" ] && exit 0
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m pip download --quiet --no-deps --only-binary=:all: onnxruntime==1.31.1 -d "$tmp"
python3 -m zipfile -e "$tmp"/onnxruntime-*.whl "$tmp/x"
mkdir -p "$root/.ort"
cp "$tmp"/x/onnxruntime/capi/libonnxruntime.so.1.31.1 "$root/.ort/"
echo "ONNX Runtime: $root/.ort/libonnxruntime.so.1.31.1"
