#!/usr/bin/env bash
# The viewer's frame rates under Xvfb + Mesa lavapipe at 1280x720 (docs/viewer.md): the
# viewer drawing as fast as it can (PHYSDIFF_VIEWER_BENCH=1), paced as in normal use (=paced), the
# bare yardstick window (=bare), then the
# CPU the viewer takes while playing (seconds 15-25 after start, no bench toggles). Needs Xvfb;
# builds the release binary first. PHYSDIFF_VIEWER_BODY=bodies|mannequin|both draws every view so
# (run it once with bodies and once without to compare the mannequin with the capsules).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
BIN=${PHYSDIFF_BIN:-$PWD/target/release/physdiff}
export PHYSDIFF_ASSETS=$PWD/assets XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
if [ -z "${DISPLAY:-}" ]; then
  Xvfb :97 -screen 0 1280x800x24 >/dev/null 2>&1 &
  XVFB=$!
  trap 'kill $XVFB' EXIT
  export DISPLAY=:97
  sleep 2
fi
# A fresh HOME each time: the viewer starts from its default settings.
fresh_home() { rm -rf /tmp/physdiff-bench-home && mkdir -p /tmp/physdiff-bench-home; }
for mode in 1 paced bare; do
  fresh_home
  echo "PHYSDIFF_VIEWER_BENCH=$mode${PHYSDIFF_VIEWER_BODY:+ body=$PHYSDIFF_VIEWER_BODY}: $(HOME=/tmp/physdiff-bench-home PHYSDIFF_VIEWER_BENCH=$mode timeout 40 "$BIN" 2>&1 | grep 'viewer bench' | tail -1 || true)"
done
fresh_home
HOME=/tmp/physdiff-bench-home timeout 30 "$BIN" >/dev/null 2>&1 &
sleep 15
PID=$(pgrep -n -x physdiff)
a=$(awk '{print $14+$15}' "/proc/$PID/stat"); sleep 10; b=$(awk '{print $14+$15}' "/proc/$PID/stat")
echo "CPU while playing (paced, normal use): $(( (b - a) / 10 )) % of one core (over 10 s)"
wait || true
