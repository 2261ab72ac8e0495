#!/usr/bin/env bash
# `make eval-real`: vigil's accuracy on real footage and on held-out synthetic seeds, in both
# core modes, as one markdown table on standard output (progress on standard error).
#
#   tests/support/eval-real.sh [VIGIL]     VIGIL: the binary (default target/debug/vigil)
#
# Real clips come from ../shared/data beside the repository (override with VIGIL_DATA); they are converted to grey
# Y4M once and cached under target/real/ (never copied into the repository). Without the
# folder the real part is skipped with a message. Synthetic scenes use seeds 301-303
# (override with SYNTH_SEEDS="..."), which no default was tuned on; SYNTH=0 skips them.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
vigil=${1:-$root/target/debug/vigil}
export RUST_LOG=${RUST_LOG:-warn}
data=${VIGIL_DATA:-$root/../shared/data}
work=$root/target/real
seeds=${SYNTH_SEEDS:-301 302 303}
mkdir -p "$work"
# A config that names only the mode gets that mode's defaults (`CoreConfig::paper()`).
printf '[core]\nmode = "paper"\n' >"$work/paper.toml"
printf '[core]\nmode = "vigil"\n' >"$work/vigil.toml"
log() { echo "eval-real: $*" >&2; }

# One row of `vigil eval --json` as "MOTA IDF1 person vehicle" (NaN as -).
scores() {
    python3 -c '
import json, sys
s = json.load(sys.stdin)
c = s["classification"]
f = lambda x: "-" if x is None else "%.3f" % x
print(f(s["mota"]), f(s["idf1"]), f(c["person_accuracy"]), f(c["vehicle_accuracy"]))'
}

real_rows() {
    if [ ! -d "$data" ]; then
        log "no real footage at $data: real clips skipped"
        return
    fi
    for clip in tud-campus pets09-s3mf1 cdnet-highway; do
        y4m=$work/$clip.y4m
        if [ ! -s "$y4m" ]; then
            log "converting $clip"
            "$data/to-y4m" "$clip" "$y4m.part" && mv "$y4m.part" "$y4m"
        fi
        for mode in paper vigil; do
            log "$clip, $mode mode"
            pred=$work/$clip-$mode.txt
            "$vigil" replay "$y4m" --config "$work/$mode.toml" --mot "$pred"
            read -r mota idf1 person vehicle < <("$vigil" eval --json --gt "$data/$clip/gt.txt" --pred "$pred" | scores)
            fm=-
            if [ "$clip" = cdnet-highway ]; then
                fm=$("$vigil" score-motion "$y4m" --cdnet "$data/$clip" --config "$work/$mode.toml" --json |
                    python3 -c 'import json,sys; print("%.3f" % json.load(sys.stdin)["f_measure"])')
                accuracy=$vehicle
            else
                accuracy=$person
            fi
            echo "| $clip | $mode | $mota | $idf1 | $accuracy | $fm |"
        done
    done
}

# The folder of a synthetic scene's clip and ground truth at a seed, rendered once.
synth_clip() {
    local dir=$work/synth/$1-$2
    [ -s "$dir/clip.y4m" ] || "$vigil" synth --scene "$1" --seed "$2" --out "$dir" >/dev/null
    echo "$dir"
}

synth_rows() {
    local scenes
    scenes=$("$vigil" synth --list | awk '{print $1}')
    for mode in paper vigil; do
        for scene in $scenes; do
            log "synthetic $scene, $mode mode"
            local args=()
            for seed in $seeds; do
                dir=$(synth_clip "$scene" "$seed")
                "$vigil" replay "$dir/clip.y4m" --config "$work/$mode.toml" --mot "$dir/pred-$mode.txt"
                args+=(--gt "$dir/gt.txt" --pred "$dir/pred-$mode.txt")
            done
            echo "$scene $mode $(eval_combined "${args[@]}")"
        done
    done
}

# `vigil eval` over several sequences, combined counts, as "MOTA IDF1 person vehicle".
eval_combined() {
    if [ $# -eq 4 ]; then
        "$vigil" eval --json "$@" | scores
    else
        "$vigil" eval --json "$@" | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)["combined"]))' | scores
    fi
}

echo "Real footage (\`make eval-real\`; class accuracy: people on tud-campus and pets09-s3mf1,"
echo "vehicles on cdnet-highway; F: CDnet pixel F-measure of the motion image, frames 470-1700)"
echo
echo "| clip | mode | MOTA | IDF1 | class accuracy | CDnet F |"
echo "|---|---|---|---|---|---|"
real_rows

# `vigil train` on the camera itself: cdnet-highway's first half (ground-truth frames up to
# 1085) with the people of the synthetic camera's seeds 1-3 of every scene (for the person
# class, which the highway has none of; their cars are left out, so the vehicle class is
# the camera's own) fits a model; both models then run the whole clip and are scored on
# the second half only (frames 1086-1700), which the fit never saw.
camera_rows() {
    [ -d "$data" ] || return 0
    local y4m=$work/cdnet-highway.y4m gt=$data/cdnet-highway/gt.txt cam=$work/camera
    mkdir -p "$cam"
    awk -F, '$1 <= 1085' "$gt" >"$cam/train-gt.txt"
    awk -F, '$1 > 1085' "$gt" >"$cam/test-gt.txt"
    local args=()
    for scene in $("$vigil" synth --list | awk '{print $1}'); do
        for seed in 1 2 3; do
            dir=$(synth_clip "$scene" "$seed")
            awk -F, '$8 == 1' "$dir/gt.txt" >"$dir/gt-person.txt"
            args+=(--clip "$dir/clip.y4m" --gt "$dir/gt-person.txt")
        done
    done
    log "fitting a model to cdnet-highway's first half"
    "$vigil" train "${args[@]}" --clip "$y4m" --gt "$cam/train-gt.txt" --out "$cam/classifier.toml" >"$cam/train.log"
    printf '[classifier]\nmodel = "classifier.toml"\n' >"$cam/trained.toml"
    for model in built-in trained; do
        local config=$work/vigil.toml
        [ "$model" = trained ] && config=$cam/trained.toml
        log "cdnet-highway second half, $model model"
        "$vigil" replay "$y4m" --config "$config" --mot "$cam/pred-$model.txt"
        awk -F, '$1 > 1085' "$cam/pred-$model.txt" >"$cam/pred-$model-test.txt"
        read -r mota idf1 _ vehicle < <("$vigil" eval --json --gt "$cam/test-gt.txt" --pred "$cam/pred-$model-test.txt" | scores)
        echo "| cdnet-highway, frames 1086-1700 | vigil, $model model | $mota | $idf1 | $vehicle |"
    done
}

echo
echo "A model fitted to the camera (\`vigil train\` on cdnet-highway's first half and the"
echo "synthetic seeds 1-3; scored on the second half; class accuracy: vehicles)"
echo
echo "| clip | mode, model | MOTA | IDF1 | class accuracy |"
echo "|---|---|---|---|---|"
camera_rows

# bgs-traffic has no ground truth: counts to judge by eye beside frames rendered from the
# predictions. Its on-screen clock (top 25 rows) is an ignore zone.
if [ -d "$data" ]; then
    y4m=$work/bgs-traffic.y4m
    [ -s "$y4m" ] || { "$data/to-y4m" bgs-traffic "$y4m.part" && mv "$y4m.part" "$y4m"; }
    printf '[core]\nmode = "vigil"\n[core.regions]\nignore = [{ left = 0, top = 0, width = 320, height = 25 }]\n' >"$work/bgs-vigil.toml"
    log "bgs-traffic, vigil mode"
    "$vigil" replay "$y4m" --config "$work/bgs-vigil.toml" --mot "$work/bgs-traffic-vigil.txt"
    echo
    awk -F, '{ n++; ids[$2] = 1; if ($8 == 1) p++; else if ($8 == 3) v++ }
        END { printf "bgs-traffic, vigil mode, clock masked (no ground truth): %d boxes (%d person, %d vehicle), %d ids\n", n, p, v, length(ids) }' \
        "$work/bgs-traffic-vigil.txt"
fi

if [ "${SYNTH:-1}" != 0 ]; then
    echo
    echo "Synthetic scenes, seeds $seeds (counts summed over the seeds; mean: of the scenes)"
    echo
    echo "| scene | mode | MOTA | IDF1 | person accuracy | vehicle accuracy |"
    echo "|---|---|---|---|---|---|"
    synth_rows | python3 -c '
import sys
rows = [l.split() for l in sys.stdin if l.strip()]
for mode in ("paper", "vigil"):
    mine = [r for r in rows if r[1] == mode]
    for r in mine:
        print("| %s | %s | %s | %s | %s | %s |" % tuple(r))
    def mean(i):
        v = [float(r[i]) for r in mine if r[i] != "-"]
        return "%.3f" % (sum(v) / len(v)) if v else "-"
    print("| **mean** | %s | %s | %s | %s | %s |" % (mode, mean(2), mean(3), mean(4), mean(5)))'
fi
