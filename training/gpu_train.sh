#!/usr/bin/env bash
# One prepared training run of the denoiser on a machine with PyTorch (a GPU if it has one): unpack
# the travelling data set, train, measure the quality-per-time curve, and leave in OUT what must
# come back (the ONNX file and its metadata, the resumable checkpoint, the log, the curve).
#
#   bash training/gpu_train.sh PACK OUT MINUTES [train_denoiser.py flags...]
#
#   PACK     a data set packed by `python3 training/pack_data.py pack DIR PACK` (about 30 MiB)
#   OUT      where the results go ($OUT on the device machine); at most 8 files, each < 16 MiB
#   MINUTES  training time (the curve's snapshots at quarters of it)
#
# Environment: WORK (scratch, default /tmp/physdiff-train); INIT (a checkpoint to start from;
# default: the shipped model rebuilt from assets/models/denoiser.onnx, widened to codec 2 by
# train_denoiser.py; "none": from scratch); MEASURE (0: no curve); PER_CONTENT (the curve's samples
# per content, 4); SIZE (small, medium, large, patch4, patch4-fade; default: the shipped model's
# size, which a start from the shipped model needs).
# The device run of record and how to read what comes back: training/README.md.
set -euo pipefail
if [ $# -lt 3 ]; then
  sed -n 2,17p "$0"
  exit 2
fi
PACK=$1 OUTDIR=$2 MINUTES=$3
shift 3
cd "$(dirname "$0")/.."
WORK=${WORK:-/tmp/physdiff-train}
PY=${PYTHON:-python3}
SIZE=${SIZE:-$($PY -c "import json; print(json.load(open('assets/models/denoiser.json'))['size'])")}
export PYTHONUNBUFFERED=1
mkdir -p "$WORK" "$OUTDIR"

echo "== unpack $PACK"
$PY training/pack_data.py unpack "$PACK" "$WORK/data"

INIT_FLAGS=()
INIT=${INIT:-shipped}
if [ "$INIT" = shipped ]; then
  echo "== the shipped model as a checkpoint"
  $PY training/tools/checkpoint_from_onnx.py --onnx assets/models/denoiser.onnx \
    --meta assets/models/denoiser.json --out "$WORK/init/denoiser-$SIZE.pt"
  INIT_FLAGS=(--init-from "$WORK/init/denoiser-$SIZE.pt")
elif [ "$INIT" != none ]; then
  INIT_FLAGS=(--init-from "$INIT")
fi

echo "== train $MINUTES minutes"
SNAP=$($PY -c "import sys; print(float(sys.argv[1]) / 4)" "$MINUTES")
$PY training/train_denoiser.py --data "$WORK/data" --out "$WORK/model" --checkpoints "$WORK/ck" \
  --size "$SIZE" --minutes "$MINUTES" --snapshot-minutes "$SNAP" --threads "$(nproc)" \
  "${INIT_FLAGS[@]}" "$@"
cp "$WORK/model/denoiser-train.log" "$OUTDIR/"
for f in denoiser.onnx denoiser.json; do
  if [ -f "$WORK/model/$f" ]; then cp "$WORK/model/$f" "$OUTDIR/"; fi
done

# The checkpoint resumes the run elsewhere; over 15 MiB it comes back in parts (cat them).
CK="$WORK/ck/denoiser-$SIZE.pt"
if [ "$(stat -c %s "$CK")" -gt $((15 << 20)) ]; then
  split -b 15M -d "$CK" "$OUTDIR/denoiser-$SIZE.pt.part"
else
  cp "$CK" "$OUTDIR/"
fi

if [ "${MEASURE:-1}" != 0 ]; then
  echo "== the curve"
  shopt -s nullglob
  snaps=("$WORK"/ck/denoiser-"$SIZE"-*min.pt)
  $PY training/measure_denoiser.py --data "$WORK/data" --evaluator assets/models/evaluator.onnx \
    --evaluator-meta assets/models/evaluator.json --threads "$(nproc)" --per-content "${PER_CONTENT:-4}" --json "$OUTDIR/curve.jsonl" \
    "${snaps[@]}" | tee "$OUTDIR/curve.txt"
fi
ls -l "$OUTDIR"
