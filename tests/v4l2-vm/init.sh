#!/bin/busybox sh
# PID 1 of the V4L2 test VM (copied into the initramfs by run.sh). Mounts the host's / over
# 9p under a RAM overlay, loads vivid and v4l2loopback, runs the command run.sh wrote to
# the shared results directory, stores its status there and powers off.
bb=/bin/busybox
$bb mkdir -p /proc /sys /dev /ro /rw /newroot
$bb mount -t proc proc /proc
$bb mount -t sysfs sys /sys
$bb mount -t devtmpfs dev /dev
out=$vigil_out
fail() {
    echo "init: $*" >/dev/ttyS0
    $bb poweroff -f
}

# Loaded by path with busybox insmod: the guest has no module tree until its root is up.
for ko in $($bb cat /modules/order); do
    case $ko in vivid.ko) continue ;; esac
    $bb insmod /modules/$ko || fail "insmod $ko"
done
$bb mount -t 9p -o trans=virtio,version=9p2000.L,ro,cache=loose hostroot /ro || fail "9p root"
$bb mount -t tmpfs -o size=512m tmpfs /rw
$bb mkdir -p /rw/upper /rw/work
$bb mount -t overlay overlay -o lowerdir=/ro,upperdir=/rw/upper,workdir=/rw/work /newroot ||
    fail "overlay"
for d in proc sys dev run tmp; do $bb mkdir -p /newroot/$d; done
$bb mount -t proc proc /newroot/proc
$bb mount -t sysfs sys /newroot/sys
$bb mount -t devtmpfs dev /newroot/dev
$bb mkdir -p /newroot/dev/pts /newroot/dev/shm
$bb mount -t devpts devpts /newroot/dev/pts
$bb mount -t tmpfs tmpfs /newroot/dev/shm
$bb mount -t tmpfs tmpfs /newroot/run
$bb mount -t tmpfs tmpfs /newroot/tmp
$bb mkdir -p "/newroot$out"
$bb mount -t 9p -o trans=virtio,version=9p2000.L,cache=mmap out "/newroot$out" || fail "9p out"
$bb ip link set lo up

# vivid: one instance with every node type (video, vbi, radio, sdr, touch...), so the checks
# also meet nodes that are not video capture. v4l2loopback: exclusive_caps makes its node
# look like a camera (capture only) once a feeder has opened the output side.
$bb insmod /modules/vivid.ko n_devs=1 || fail "insmod vivid"
$bb insmod /modules/v4l2loopback.ko devices=1 video_nr=9 exclusive_caps=1 \
    card_label=vigil-loopback max_buffers=4 || fail "insmod v4l2loopback"

# vigil_init=systemd: the root's own systemd becomes PID 1 (for the service check). It
# boots to vigil-vm.target, whose one service runs the command and powers off. The units
# live in the RAM overlay: the host's root is never written.
if $bb grep -qw vigil_init=systemd /proc/cmdline; then
    units=/newroot/etc/systemd/system
    $bb mkdir -p $units
    {
        echo "#!/bin/sh"
        echo "/bin/sh $out/cmd >$out/guest.log 2>&1"
        echo "echo \$? >$out/rc"
        echo "sync"
        echo "systemctl poweroff --force --force"
    } >/newroot/vigil-vm-checks.sh
    {
        echo "[Unit]"
        echo "Description=vigil checks under systemd"
        echo "After=sysinit.target"
        echo "[Service]"
        echo "Type=oneshot"
        echo "ExecStart=/bin/sh /vigil-vm-checks.sh"
    } >$units/vigil-vm-checks.service
    {
        echo "[Unit]"
        echo "Description=vigil VM checks"
        echo "Wants=vigil-vm-checks.service"
        echo "AllowIsolate=yes"
    } >$units/vigil-vm.target
    # The default target, not systemd.unit= on the command line: systemd may take the root
    # for a container's (it is this machine's) and then ignores the kernel command line.
    $bb ln -sf vigil-vm.target $units/default.target
    # systemd finds /proc, /sys, /dev and /run mounted and keeps them.
    exec $bb switch_root /newroot /lib/systemd/systemd
fi

$bb chroot /newroot /bin/sh "$out/cmd" >"/newroot$out/guest.log" 2>&1
echo $? >"/newroot$out/rc"
$bb sync
$bb umount "/newroot$out"
$bb poweroff -f
