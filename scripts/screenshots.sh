#!/usr/bin/env bash
# PNG screenshots of the real Rerun 0.36.3 viewer showing .rrd files, on a machine with
# no display and no GPU.
#
#   scripts/screenshots.sh [--install] [--time SECS] [--size WxH] [--views-only] OUT_DIR [FILE.rrd...]
#
# With no .rrd files it records its own defaults with $MIXRANK (default target/release/mixrank):
# a LunarLander query of 6 trajectories, one Fetch trajectory, one synthetic item and one
# trajectory of the generic reach set.
#
# How: `rerun --headless` drives the viewer in an offscreen egui harness (no X server needed),
# rendering with Mesa's lavapipe software Vulkan; `--screenshot-to` saves a PNG and quits.
# mixrank's blueprint sets playback to playing (once), so where the time cursor is at that
# moment would depend on frame timing; instead we load a small extra blueprint into the same
# blueprint store that pins the cursor to --time (a 1 ns loop selection plus a fast playback
# speed: the first played frame overshoots and wraps to the selection's start, then stays).
# Consequence: the time panel shows "1000x" speed and the loop-selection button lit.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv=${RERUN_VENV:-$root/target/rerun-venv}   # under target/: ignored by git
mixrank=${MIXRANK:-$root/target/release/mixrank}
install=0 secs=2 size=1600x1000 views_only=0   # 2 s: inside even the shortest bundled trajectories (reach runs about 4.7 s)

usage() { sed -n '2,8s/^# \{0,1\}//p' "$0"; exit "${1:-0}"; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --install) install=1 ;;
    --time) secs=${2:?--time needs seconds}; shift ;;
    --size) size=${2:?--size needs WxH}; shift ;;
    --views-only) views_only=1 ;;   # collapse side panels and time panel (to a bar)
    -h|--help) usage ;;
    -*) echo "unknown option $1" >&2; usage 2 >&2 ;;
    *) break ;;
  esac
  shift
done
[[ $# -ge 1 ]] || usage 2 >&2
out=$1; shift

# --- Dependencies: say what is missing (and how to get it) unless --install was given. ---
missing=0
ver=$("$venv/bin/rerun" --version 2>/dev/null || true)   # (not `| grep -q`: SIGPIPE + pipefail)
if [[ $ver != "rerun-cli 0.36.3 "* ]]; then
  cmd="python3 -m venv '$venv' && '$venv/bin/pip' install rerun-sdk==0.36.3"
  if [[ $install == 1 ]]; then eval "$cmd"; else echo "missing Rerun 0.36.3 viewer; run: $cmd" >&2; missing=1; fi
fi
# lavapipe (software Vulkan); Mesa's GL fallback makes the headless viewer panic
# ("Failed to get render context").
if ! compgen -G '/usr/share/vulkan/icd.d/lvp_icd.*.json' >/dev/null; then
  cmd="apt-get update && apt-get install -y mesa-vulkan-drivers"
  if [[ $install == 1 ]]; then
    if [[ $(id -u) == 0 ]]; then eval "$cmd"; else eval "sudo sh -c '$cmd'"; fi
  else echo "missing lavapipe (software Vulkan); run as root: $cmd" >&2; missing=1; fi
fi
[[ $missing == 0 ]] || exit 1

work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
mkdir -p "$out"

# --- No files given: record the defaults. ---
if [[ $# -eq 0 ]]; then
  [[ -x $mixrank ]] || { echo "no mixrank binary at $mixrank (set MIXRANK)" >&2; exit 1; }
  rec() { "$mixrank" record --cache-dir "$work/cache" --out "$out/$1.rrd" "${@:2}" >&2; }
  rec lunar_lander_query6 --dataset lunar_lander --query p0_r000,p2_r001,p4_r002,p6_r003,p8_r004,p9_r005
  rec fetch_top_s0_g0_p00 --dataset fetch --id top_s0_g0_p00
  rec synthetic_g0_0000 --dataset synthetic --id g0_0000
  rec reach_r04 --dataset reach --id r04
  set -- "$out/lunar_lander_query6.rrd" "$out/fetch_top_s0_g0_p00.rrd" "$out/synthetic_g0_0000.rrd" \
    "$out/reach_r04.rrd"
fi

# The viewer keeps state/analytics under XDG dirs: isolate them so runs are reproducible.
# RUST_LOG=error: info/warn log lines otherwise show up as toasts over the selection panel.
export XDG_RUNTIME_DIR=$work XDG_DATA_HOME=$work XDG_CONFIG_HOME=$work RUST_LOG=error WGPU_BACKEND=vulkan

for rrd in "$@"; do
  png=$out/$(basename "${rrd%.*}").png
  extra=()
  # Write the pinning blueprint (static components win over the recording's temporal ones
  # and over what the viewer writes back), then give it the recording's blueprint store id
  # so it merges into that blueprint instead of replacing it.
  bp_id=$("$venv/bin/python" - "$rrd" "$work/pin.rbl" "$secs" "$views_only" <<'EOF'
import sys
import rerun as rr
from rerun.blueprint.archetypes import PanelBlueprint, TimePanelBlueprint
from rerun.experimental import RrdReader
from rerun_bindings import new_blueprint, save_blueprint

rrd, out, secs, views_only = sys.argv[1:]
bps = RrdReader(rrd).blueprints()
if bps:
    bp = bps[0]
    s = rr.RecordingStream._from_native(new_blueprint(
        application_id=bp.application_id, make_default=False, make_thread_default=False))
    time_panel = {"state": "collapsed"} if views_only == "1" else {}
    if RrdReader(rrd).store().schema().index_columns():  # static-only recordings: no time
        ns = round(float(secs) * 1e9)
        time_panel.update(play_state="playing", loop_mode="selection", playback_speed=1000.0,
                          time_selection=rr.datatypes.AbsoluteTimeRange(ns, ns + 1))
    if time_panel:
        s.log("time_panel", TimePanelBlueprint(**time_panel), static=True)
    if views_only == "1":
        for panel in ("blueprint_panel", "selection_panel"):
            s.log(panel, PanelBlueprint(state="collapsed"), static=True)
    save_blueprint(out, s.to_native())
    print(bp.recording_id)
EOF
)
  if [[ -n $bp_id ]]; then
    "$venv/bin/rerun" rrd route --recording-id "$bp_id" -o "$work/pin-routed.rbl" "$work/pin.rbl" 2>/dev/null
    extra=("$work/pin-routed.rbl")
  fi
  # --port 0: the headless viewer also starts a gRPC server; don't collide with a running one.
  timeout 300 "$venv/bin/rerun" --headless --port 0 --window-size "$size" \
    --screenshot-to "$png" "$rrd" "${extra[@]}"
  [[ -s $png ]] || { echo "no screenshot made for $rrd" >&2; exit 1; }
  echo "$png"
done
