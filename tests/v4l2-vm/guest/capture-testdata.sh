#!/bin/sh
# Runs in the guest: saves one real driver buffer of each format vigil converts into
# testdata/v4l2/ (the directory given as $1), with a .json sidecar stating its layout.
# vivid gives GREY, YUYV, NV12, YU12 at its smallest webcam size (320x180); GREY is also
# taken with padded rows (bytesperline 384) to pin the stride handling on a real buffer.
# MJPG comes from v4l2loopback ($2, fed 320x240 MJPEG by the harness).
set -eu
out=$1
loop=${2:-}
vivid=/dev/video0

grab() { # DEVICE NAME FMT W H BPL
    dev=$1 name=$2 fmt=$3 w=$4 h=$5 bpl=$6
    v4l2-ctl -d "$dev" --set-fmt-video=width=$w,height=$h,pixelformat=$fmt${bpl:+,bytesperline=$bpl} >/dev/null
    got=$(v4l2-ctl -d "$dev" --get-fmt-video)
    gw=$(echo "$got" | sed -n 's/.*Width\/Height *: *\([0-9]*\)\/\([0-9]*\).*/\1/p')
    gh=$(echo "$got" | sed -n 's/.*Width\/Height *: *\([0-9]*\)\/\([0-9]*\).*/\2/p')
    gb=$(echo "$got" | sed -n 's/.*Bytes per Line *: *\([0-9]*\).*/\1/p')
    v4l2-ctl -d "$dev" --stream-mmap=4 --stream-skip=3 --stream-count=1 --stream-to="$out/$name.raw" >/dev/null 2>&1
    printf '{"format":"%s","width":%s,"height":%s,"bytesperline":%s,"bytes":%s}\n' \
        "$fmt" "$gw" "$gh" "$gb" "$(wc -c <"$out/$name.raw")" >"$out/$name.json"
    echo "captured $name: $(cat "$out/$name.json")"
}

grab $vivid vivid-grey-320x180 GREY 320 180 ""
grab $vivid vivid-grey-320x180-bpl384 GREY 320 180 384
grab $vivid vivid-yuyv-320x180 YUYV 320 180 ""
grab $vivid vivid-nv12-320x180 NV12 320 180 ""
grab $vivid vivid-yu12-320x180 YU12 320 180 ""
if [ -n "$loop" ]; then
    grab "$loop" loopback-mjpg-320x240 MJPG 320 240 ""
fi
