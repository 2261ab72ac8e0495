#!/usr/bin/env bash
# `make test-v4l2`: vigil on real V4L2 drivers. Boots Debian's own kernel under qemu with
# vivid (the kernel's virtual camera) and v4l2loopback loaded, runs the checks of
# tests/v4l2_vm.rs inside, powers off, and exits with their status.
#
#   tests/v4l2-vm/run.sh [TEST-FILTER...]     (as root on Debian 12; installs what it needs)
#   VIGIL_VM_CAPTURE_TESTDATA=1 tests/v4l2-vm/run.sh   saves new driver buffers into
#                                                       testdata/v4l2/ instead of checking
#
# Design, and why:
# * The guest's root is this machine's / over 9p (read-only, with a RAM overlay), so the
#   guest runs the binaries built here; only results leave it, through one writable share.
#   Build on the host, run in the guest: code under emulation is 10-30x slower.
# * The kernel is booted as an ELF vmlinux through its PVH entry point: under qemu's
#   software emulation (TCG) the bzImage's real-mode setup and decompressor cost ~20 s.
# * KVM is used only where /proc/cpuinfo shows vmx or svm. Some hosts expose a /dev/kvm
#   that cannot run a stock kernel (PVM); TCG works everywhere.
# * No network device: the checks talk to the daemon on the guest's own loopback.
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
here=$root/tests/v4l2-vm
cache=${VIGIL_VM_CACHE:-$root/target/v4l2-vm}
timeout_s=${VIGIL_VM_TIMEOUT:-1200}
cpus=${VIGIL_VM_CPUS:-2}
mem=${VIGIL_VM_MEM:-2G}
start=$(date +%s)

say() { echo "test-v4l2: $*" >&2; }
die() {
    say "FAILED: $*"
    exit 1
}

# --- prerequisites -------------------------------------------------------------------
[ "$(id -u)" = 0 ] || die "needs root (apt-get, and qemu reading / for the guest's root)"
command -v apt-get >/dev/null || die "needs a Debian-like system with apt-get"
# The guest mounts fresh tmpfs on /tmp, /run and /dev/shm, which hide a repository there.
case "$root/" in
    /tmp/* | /run/* | /dev/shm/*)
        die "the repository ($root) is under a directory the guest mounts afresh (/tmp, /run, /dev/shm); clone it elsewhere" ;;
esac

apt_install() {
    local missing=()
    for p in "$@"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
            missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return
    say "installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null ||
        die "apt-get install ${missing[*]} failed"
}
apt_install qemu-system-x86 linux-image-amd64 v4l-utils ffmpeg busybox-static kmod xz-utils \
    make gcc libc6-dev bzip2 v4l2loopback-source

# The newest installed kernel that ships vivid.
kver=
for dir in $(ls -d /lib/modules/*/ | sort -V -r); do
    v=$(basename "$dir")
    if [ -e "$dir/kernel/drivers/media/test-drivers/vivid/vivid.ko" ] && [ -e "/boot/vmlinuz-$v" ]; then
        kver=$v
        break
    fi
done
[ -n "$kver" ] || die "no installed kernel has vivid.ko (apt-get install linux-image-amd64)"
apt_install "linux-headers-$kver"
busybox=$(command -v busybox)
file -L "$busybox" 2>/dev/null | grep -q "statically linked" || busybox=/bin/busybox
[ -x "$busybox" ] || die "no static busybox (apt-get install busybox-static)"
mkdir -p "$cache"
say "kernel $kver, cache $cache"

# --- kernel: unpack the bzImage's xz payload into an ELF vmlinux ------------------------
vmlinux=$cache/vmlinux-$kver
if [ ! -s "$vmlinux" ]; then
    img=/boot/vmlinuz-$kver
    # The payload starts at the xz magic FD 37 7A 58 5A 00; trailing bytes after the
    # stream are ignored (xz complains about them, so its status is not trusted: the ELF
    # header is checked instead).
    off=$(grep -abo $'\xfd7zXZ\x00' "$img" | head -1 | cut -d: -f1) || true
    [ -n "$off" ] || die "$img: no xz payload found"
    tail -c +$((off + 1)) "$img" | xz -dc >"$vmlinux.tmp" 2>/dev/null || true
    head -c 4 "$vmlinux.tmp" | grep -q $'\x7fELF' || die "$img: the payload is not an ELF vmlinux"
    mv "$vmlinux.tmp" "$vmlinux"
fi

# --- v4l2loopback, built for the guest's kernel (not uname -r) --------------------------
loopko=$cache/v4l2loopback-$kver.ko
if [ ! -s "$loopko" ]; then
    src=$(ls /usr/src/v4l2loopback*.tar.* 2>/dev/null | head -1)
    [ -n "$src" ] || die "no v4l2loopback source in /usr/src (apt-get install v4l2loopback-source)"
    build=$cache/v4l2loopback-build
    rm -rf "$build" && mkdir -p "$build"
    tar -xf "$src" -C "$build"
    moddir=$(dirname "$(find "$build" -name v4l2loopback.c | head -1)")
    make -s -C "/lib/modules/$kver/build" M="$moddir" modules >"$build/make.log" 2>&1 ||
        die "building v4l2loopback for $kver failed: see $build/make.log"
    cp "$moddir/v4l2loopback.ko" "$loopko"
fi

# --- the loopback feeder -----------------------------------------------------------------
feeder=$cache/feeder
if [ ! -x "$feeder" ] || [ "$here/feeder.c" -nt "$feeder" ]; then
    gcc -O2 -static -Wall -o "$feeder" "$here/feeder.c" || die "building the feeder failed"
fi

# --- initramfs: busybox, /init and the modules the guest needs before its root exists ----
modules="virtio_pci 9pnet_virtio 9p overlay vivid"
initrd=$cache/initramfs-$kver.cpio
key=$(cat "$here/init.sh" "$loopko" | md5sum | cut -c1-12)
if [ ! -s "$initrd" ] || [ "$(cat "$initrd.key" 2>/dev/null)" != "$key" ]; then
    tree=$cache/initramfs
    rm -rf "$tree" && mkdir -p "$tree/bin" "$tree/modules"
    cp "$busybox" "$tree/bin/busybox"
    cp "$here/init.sh" "$tree/init" && chmod +x "$tree/init"
    : >"$tree/modules/order"
    for m in $modules; do
        modprobe -S "$kver" --show-depends "$m" | awk '$1 == "insmod" { print $2 }'
    done | awk '!seen[$0]++' | while read -r ko; do
        cp "$ko" "$tree/modules/"
        basename "$ko" >>"$tree/modules/order"
    done
    cp "$loopko" "$tree/modules/v4l2loopback.ko"
    (cd "$tree" && find . | "$busybox" cpio -o -H newc 2>/dev/null) >"$initrd"
    echo "$key" >"$initrd.key"
fi

# --- host build: the daemon and the check binary --------------------------------------------
# The daemon is tested as it is deployed, a release build (VIGIL_VM_PROFILE=dev for a quicker
# but slower-running debug build): under emulation a debug pipeline cannot keep up with 25 fps.
profile=${VIGIL_VM_PROFILE:-release}
say "building vigil ($profile) and the checks (host)"
cd "$root"
cargo build --profile "$profile" --bin vigil
bindir=$root/target/$([ "$profile" = dev ] && echo debug || echo "$profile")
checks=$(cargo test --test v4l2_vm --no-run --message-format=json 2>/dev/null |
    grep '"name":"v4l2_vm"' | sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -1)
[ -x "$checks" ] || die "could not build tests/v4l2_vm.rs (run: cargo test --test v4l2_vm --no-run)"

# --- clips for the loopback, converted on the host at native speed ------------------------
feeds=$cache/feeds
mkdir -p "$feeds"
# SMPTE bars: content for every format and no motion, so the throughput checks measure
# capture and conversion, not how busy the scene keeps the core.
src="smptebars=size=640x480:rate=30"
if [ ! -s "$feeds/bars-640x480.yuyv" ]; then
    ffmpeg -v error -y -f lavfi -i "$src" -t 2 -pix_fmt yuyv422 -f rawvideo "$feeds/bars-640x480.yuyv"
fi
if [ ! -s "$feeds/bars-640x480.mjpg" ]; then
    ffmpeg -v error -y -f lavfi -i "$src" -t 2 -pix_fmt yuvj422p -c:v mjpeg -q:v 5 -f mjpeg \
        "$feeds/bars-640x480.mjpg"
fi
# A synthetic clip with ground truth for the known-clip check: the same frames as YUYV
# (luma bit for bit: full range in, full range out) and as MJPG, and `vigil replay` of the
# clip itself, which the run through the loopback is scored against.
known=$feeds/known-mixed-traffic-301
if [ ! -s "$known/replay.txt" ] || [ "$bindir/vigil" -nt "$known/replay.txt" ]; then
    rm -rf "$known"
    "$bindir/vigil" --log-level warn synth --scene mixed-traffic --seed 301 --out "$known" >/dev/null
    full="scale=in_range=full:out_range=full"
    ffmpeg -v error -y -i "$known/clip.y4m" -vf "$full" -pix_fmt yuyv422 -f rawvideo \
        "$known/clip.yuyv"
    ffmpeg -v error -y -i "$known/clip.y4m" -vf "$full" -pix_fmt yuvj422p -c:v mjpeg -q:v 3 \
        -f mjpeg "$known/clip.mjpg"
    "$bindir/vigil" --log-level warn replay "$known/clip.y4m" --mot "$known/replay.txt" ||
        die "vigil replay of the known clip failed"
fi
capture_testdata=${VIGIL_VM_CAPTURE_TESTDATA:-0}
if [ "$capture_testdata" = 1 ] && [ ! -s "$feeds/testsrc-320x240.mjpg" ]; then
    ffmpeg -v error -y -f lavfi -i testsrc2=size=320x240:rate=30 -t 1 -pix_fmt yuvj422p \
        -c:v mjpeg -q:v 5 -f mjpeg "$feeds/testsrc-320x240.mjpg"
fi

# --- boot ------------------------------------------------------------------------------------
accel="-accel tcg,thread=multi -cpu max"
if [ -w /dev/kvm ] && grep -qwE 'vmx|svm' /proc/cpuinfo; then
    accel="-accel kvm -cpu host"
fi

booted=()
keep_logs() {
    local b
    for b in "${booted[@]}"; do
        rm -rf "$cache/last-${b%%=*}"
        cp -r "${b#*=}" "$cache/last-${b%%=*}" 2>/dev/null || true
        rm -rf "${b#*=}"
    done
}
trap keep_logs EXIT

# boot NAME CMDLINE-EXTRA COMMAND...: boots the guest, runs COMMAND (with the checks'
# environment) as root, and leaves its status in $out/rc. The daemon logs and configs of
# the last boot of each kind are kept in $cache/last-NAME.
boot() {
    local name=$1 append=$2
    shift 2
    out=$(mktemp -d "${TMPDIR:-/tmp}/vigil-v4l2-vm.XXXXXX")
    booted+=("$name=$out")
    : >"$out/guest.log"
    {
        echo "export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin:${CARGO_HOME:-/root/.cargo}/bin"
        echo "export HOME=/root TERM=dumb RUST_BACKTRACE=1"
        echo "export VIGIL_VM=1 VIGIL_VM_FEEDER=$feeder VIGIL_VM_FEEDS=$feeds VIGIL_VM_OUT=$out"
        echo "export VIGIL_BIN=$bindir/vigil VIGIL_VM_KNOWN=$known VIGIL_VM_ROOT=$root"
        echo "cd $root"
        printf '%q ' "$@"
        echo
    } >"$out/cmd"
    say "booting $kver under qemu (${accel%% -cpu*}, $name), $cpus CPUs, timeout ${timeout_s}s"
    # shellcheck disable=SC2086 # $accel is several words
    timeout --foreground -k 5 "$timeout_s" qemu-system-x86_64 -nodefaults -no-reboot -M q35 $accel \
        -smp "$cpus" -m "$mem" -display none -serial "file:$out/console.log" \
        -kernel "$vmlinux" -initrd "$initrd" \
        -append "console=ttyS0 quiet mitigations=off cryptomgr.notests panic=-1 vigil_out=$out $append" \
        -fsdev local,id=hostroot,path=/,security_model=none,readonly=on,multidevs=remap \
        -device virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot \
        -fsdev local,id=out,path="$out",security_model=none \
        -device virtio-9p-pci,fsdev=out,mount_tag=out &
    local qemu=$!
    tail -n +1 -f --pid=$qemu "$out/guest.log" &
    local qrc=0
    wait $qemu || qrc=$?
    sleep 0.3
    if [ $qrc = 124 ] || [ $qrc = 137 ]; then
        tail -n 40 "$out/console.log" >&2 || true
        die "the VM ($name) did not finish within ${timeout_s}s (VIGIL_VM_TIMEOUT)"
    fi
    if [ ! -s "$out/rc" ]; then
        tail -n 60 "$out/console.log" >&2 || true
        die "the VM ($name) stopped before the checks finished (qemu status $qrc; guest console above)"
    fi
}

# The systemd check needs systemd as PID 1: a boot of its own (see init.sh).
systemd_check=service_runs_under_systemd
if [ "$capture_testdata" = 1 ]; then
    # shellcheck disable=SC2016 # expanded in the guest
    boot capture "" sh -c 'mkdir -p "$VIGIL_VM_OUT/testdata" &&
        { "$VIGIL_VM_FEEDER" /dev/video9 MJPG 320 240 30 "$VIGIL_VM_FEEDS/testsrc-320x240.mjpg" \
            >/dev/null & sleep 1; exec sh "$VIGIL_VM_ROOT/tests/v4l2-vm/guest/capture-testdata.sh" \
            "$VIGIL_VM_OUT/testdata" /dev/video9; }'
    [ "$(cat "$out/rc")" = 0 ] || die "capturing testdata failed (log above)"
    cp "$out"/testdata/* "$root/testdata/v4l2/"
    say "saved new driver buffers in testdata/v4l2/; regenerate the goldens with"
    say "  VIGIL_REGEN_GOLDEN=1 cargo test --test convert_testdata"
    exit 0
fi
if [ $# = 0 ] || [ "$*" != "$systemd_check" ]; then
    boot checks "" "$checks" --ignored --test-threads=1 --nocapture --skip "$systemd_check" "$@"
    rc=$(cat "$out/rc")
    [ "$rc" = 0 ] || die "V4L2 checks failed in the VM (status $rc; log above), after $(($(date +%s) - start))s"
fi
if [ $# = 0 ] || [ "$*" = "$systemd_check" ]; then
    boot systemd "vigil_init=systemd systemd.show_status=0" \
        "$checks" --ignored --test-threads=1 --nocapture --exact "$systemd_check"
    rc=$(cat "$out/rc")
    [ "$rc" = 0 ] || die "the systemd check failed in the VM (status $rc; log above), after $(($(date +%s) - start))s"
fi
say "all V4L2 checks passed in $(($(date +%s) - start))s"
