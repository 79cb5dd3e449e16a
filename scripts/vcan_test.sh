#!/usr/bin/env bash
# `shocklog capture` and `replay` on a real Linux CAN stack.
#
# The machines here run a kernel without CAN (an AF_CAN socket fails with errno 97) and
# their /dev/kvm cannot run a stock kernel, so this boots Debian's own kernel under qemu's
# TCG emulation with an initramfs holding busybox, the CAN modules, can-utils and the
# shocklog binary, runs the tests on a `vcan0` interface inside the VM, brings the results
# back as a tar written to a raw virtio disk, and checks them here.
#
#   scripts/vcan_test.sh [SHOCKLOG_BINARY]     default ${CARGO_TARGET_DIR:-target}/debug/shocklog
#
# Environment:
#   VCAN_FRAMES=20000        frames cangen sends in the capture test
#   VCAN_SKIP_SHOCKLOG=1     boot, modules, vcan, cangen -> candump and canplayer only
#   VCAN_CACHE=DIR           package cache (default $HOME/.cache/shocklog-vcan), one
#                            folder per kernel version
#   VCAN_KEEP=DIR            keep the VM's results (tar contents, console log) in DIR
#   VCAN_TIMEOUT=300         hard limit of the VM's run, seconds
#   VCAN_MEM=512M            the VM's memory
#   VCAN_SMP=1               the VM's CPUs (TCG runs one host thread per CPU)
#
# Needs bash, coreutils, awk, cpio, tar, apt-get/dpkg (Debian), python3 (for the JSON of
# `shocklog inspect`); installs qemu-system-x86 and cpio if missing (as root).
# Exit status: 0 all checks passed, 1 a check failed or the harness could not run.
set -euo pipefail

say() { echo "vcan_test: $*" >&2; }
die() {
    echo "vcan_test: error: $*" >&2
    exit 1
}

FRAMES=${VCAN_FRAMES:-20000}
SKIP_SHOCKLOG=${VCAN_SKIP_SHOCKLOG:-0}
VM_TIMEOUT=${VCAN_TIMEOUT:-300}
VM_MEM=${VCAN_MEM:-512M}
VM_CPUS=${VCAN_SMP:-1}
SHOCKLOG=${1:-${CARGO_TARGET_DIR:-target}/debug/shocklog}
[[ $FRAMES =~ ^[1-9][0-9]*$ ]] || die "VCAN_FRAMES must be a positive integer, got \`$FRAMES\`"
[[ $VM_CPUS =~ ^[1-9][0-9]*$ ]] || die "VCAN_SMP must be a CPU count, got \`$VM_CPUS\`"
[[ $VM_TIMEOUT =~ ^[1-9][0-9]*$ ]] || die "VCAN_TIMEOUT must be seconds, got \`$VM_TIMEOUT\`"
if [[ $SKIP_SHOCKLOG != 1 ]]; then
    [[ -x $SHOCKLOG ]] || die "no shocklog binary at \`$SHOCKLOG\`
hint: build it with \`cargo test --no-run\`, pass its path, or set VCAN_SKIP_SHOCKLOG=1"
    SHOCKLOG=$(realpath "$SHOCKLOG")
fi
script_start=$(date +%s.%N)
elapsed() { awk -v a="$script_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

# --- host tools -------------------------------------------------------------------------
apt_updated=0
apt_update_once() {
    if [[ $apt_updated == 0 ]]; then
        say "apt-get update"
        apt-get update -qq >&2 || die "apt-get update failed"
        apt_updated=1
    fi
}
need_packages=()
command -v qemu-system-x86_64 >/dev/null || need_packages+=(qemu-system-x86)
command -v cpio >/dev/null || need_packages+=(cpio)
command -v strip >/dev/null || need_packages+=(binutils)
if [[ $SKIP_SHOCKLOG != 1 ]] && ! command -v python3 >/dev/null; then need_packages+=(python3); fi
if ((${#need_packages[@]})); then
    [[ $(id -u) == 0 ]] || die "missing ${need_packages[*]} (install them, or run as root)"
    say "installing ${need_packages[*]}"
    if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        "${need_packages[@]}" >&2; then
        apt_update_once
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            "${need_packages[@]}" >&2 || die "apt-get install ${need_packages[*]} failed"
    fi
fi
for tool in apt-get apt-cache dpkg ldd awk tar xz zstd gzip; do
    case $tool in
    xz | zstd | gzip) ;; # only needed for compressed modules, checked there
    *) command -v "$tool" >/dev/null || die "\`$tool\` not found (this script needs Debian's apt and dpkg)" ;;
    esac
done

# --- the kernel and the packages, cached per kernel version -----------------------------
kernel_package() {
    apt-cache depends --no-recommends --no-suggests linux-image-amd64 2>/dev/null |
        awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9].*-amd64$/ { print $2; exit }'
}
kpkg=$(kernel_package)
if [[ -z $kpkg ]]; then
    apt_update_once
    kpkg=$(kernel_package)
fi
[[ -n $kpkg ]] || die "cannot resolve linux-image-amd64 to a linux-image-<version>-amd64 package (apt-cache depends linux-image-amd64)"
kver=${kpkg#linux-image-}
candidate() { apt-cache policy "$1" | awk '$1 == "Candidate:" { print $2; exit }'; }
versions="$kpkg=$(candidate "$kpkg") busybox-static=$(candidate busybox-static) can-utils=$(candidate can-utils)"
cache=${VCAN_CACHE:-${HOME:-/root}/.cache/shocklog-vcan}/$kver

# The modules to load, in this order, each after its own dependencies (their `depends=`).
# virtio_pci and virtio_blk give the VM the raw disk its results are written to.
WANTED_MODULES=(can-dev vcan can can-raw virtio_pci virtio_blk)

build_cache() {
    local tmp
    tmp=$(mktemp -d "${cache%/*}/.build.XXXXXX")
    say "downloading $versions into $cache"
    # apt-get download as root warns that the _apt user cannot write here; harmless.
    (cd "$tmp" && apt-get download -qq "$kpkg" busybox-static can-utils 2>&1 | grep -v 'unsandboxed' >&2) || true
    local deb
    for deb in "$kpkg" busybox-static can-utils; do
        compgen -G "$tmp/${deb}_*.deb" >/dev/null || die "apt-get download $deb failed"
    done
    mkdir -p "$tmp/x"
    for deb in "$tmp"/*.deb; do dpkg -x "$deb" "$tmp/x"; done
    rm -f "$tmp"/*.deb

    mkdir -p "$tmp/cache/modules" "$tmp/cache/bin"
    cp "$tmp/x/boot/vmlinuz-$kver" "$tmp/cache/vmlinuz"
    cp "$tmp/x/boot/config-$kver" "$tmp/cache/config"
    cp "$tmp/x/bin/busybox" "$tmp/cache/bin/busybox"
    local tool
    for tool in candump cangen canplayer; do cp "$tmp/x/usr/bin/$tool" "$tmp/cache/bin/"; done

    local moddir="$tmp/x/lib/modules/$kver"
    [[ -d $moddir ]] || die "the kernel package has no lib/modules/$kver"
    declare -A path_of=() builtin=() done_module=()
    local f name
    while IFS= read -r f; do
        name=${f##*/}
        name=${name%%.ko*}
        path_of[${name//-/_}]=$f
    done < <(find "$moddir" -name '*.ko*')
    if [[ -f $moddir/modules.builtin ]]; then
        while IFS= read -r f; do
            name=${f##*/}
            name=${name%%.ko*}
            builtin[${name//-/_}]=1
        done <"$moddir/modules.builtin"
    fi
    : >"$tmp/cache/modules/order"
    add_module() {
        local name=${1//-/_} src deps dep
        [[ -n ${done_module[$name]:-} ]] && return 0
        done_module[$name]=1
        if [[ -n ${builtin[$name]:-} ]]; then
            say "module $name is built into $kver"
            return 0
        fi
        src=${path_of[$name]:-}
        [[ -n $src ]] || die "module $name is neither in $kpkg nor built in"
        case $src in
        *.ko) cp "$src" "$tmp/cache/modules/$name.ko" ;;
        *.ko.xz) xz -dc "$src" >"$tmp/cache/modules/$name.ko" ;;
        *.ko.zst) zstd -qdc "$src" >"$tmp/cache/modules/$name.ko" ;;
        *.ko.gz) gzip -dc "$src" >"$tmp/cache/modules/$name.ko" ;;
        *) die "module $src: unknown compression" ;;
        esac
        deps=$(tr '\0' '\n' <"$tmp/cache/modules/$name.ko" | awk -F= '$1 == "depends" && !seen++ { print $2 }')
        for dep in ${deps//,/ }; do add_module "$dep"; done
        echo "$name" >>"$tmp/cache/modules/order"
    }
    for name in "${WANTED_MODULES[@]}"; do add_module "$name"; done
    echo "$versions" >"$tmp/cache/versions"
    rm -rf "$cache" "$tmp/x"
    mv "$tmp/cache" "$cache"
    rmdir "$tmp"
}
mkdir -p "${cache%/*}"
if [[ ! -f $cache/versions || $(cat "$cache/versions") != "$versions" ]]; then
    build_cache
else
    say "cached $versions in $cache"
fi

# --- the initramfs ----------------------------------------------------------------------
work=$(mktemp -d "${TMPDIR:-/tmp}/shocklog-vcan.XXXXXX")
cleanup() { rm -rf "$work"; }
trap cleanup EXIT
root=$work/root
mkdir -p "$root"/{bin,usr/bin,lib,proc,sys,dev,tmp,root,modules}
cp "$cache/bin/busybox" "$root/bin/busybox"
for applet in $("$root/bin/busybox" --list); do
    [[ -e $root/bin/$applet ]] || ln -s busybox "$root/bin/$applet"
done
cp "$cache"/modules/* "$root/modules/"

# A dynamically linked program with the shared libraries and the loader ldd names.
copy_program() {
    local src=$1 dest=$2 lib
    cp "$src" "$root$dest"
    while IFS= read -r lib; do
        [[ -e $root$lib ]] && continue
        mkdir -p "$root${lib%/*}"
        cp -L "$lib" "$root$lib"
    done < <(ldd "$src" 2>/dev/null | awk '{ for (i = 1; i <= NF; i++) if ($i ~ /^\//) print $i }')
}
for tool in candump cangen canplayer; do copy_program "$cache/bin/$tool" "/usr/bin/$tool"; done
if [[ $SKIP_SHOCKLOG != 1 ]]; then
    # The dev binary carries ~700 MB of debug info; the VM needs only the code.
    strip -o "$work/shocklog" "$SHOCKLOG" 2>/dev/null || cp "$SHOCKLOG" "$work/shocklog"
    copy_program "$work/shocklog" /usr/bin/shocklog
fi

# The log replayed at --speed 1: 200 frames 10 ms apart (1.99 s from first to last).
TIMED_FRAMES=200
awk -v n=$TIMED_FRAMES 'BEGIN {
    for (i = 0; i < n; i++)
        printf "(%d.%06d) vcan0 %03X#%016X\n", 1765432100 + int(i / 100), (i % 100) * 10000, 256 + i % 16, i
}' >"$root/timed.log"

cat >"$root/test.env" <<EOF
FRAMES=$FRAMES
TIMED_FRAMES=$TIMED_FRAMES
SKIP_SHOCKLOG=$SKIP_SHOCKLOG
EOF

cat >"$root/init" <<'INIT'
#!/bin/sh
# PID 1 inside the VM: load the CAN modules, create vcan0, run the tests, write /out as a
# tar to the raw disk /dev/vda and power off.
export PATH=/bin:/usr/bin HOME=/root
. /test.env
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mkdir -p /out
echo 8388608 >/proc/sys/net/core/rmem_max

log() {
    echo "vcan: $*" >/dev/console
    echo "$*" >>/out/vm.log
}
now() { cut -d' ' -f1 /proc/uptime; }
mark() { echo "$1=$(now)" >>/out/times; }
stats() {
    for f in tx_packets rx_packets tx_dropped rx_dropped; do
        echo "$f=$(cat /sys/class/net/vcan0/statistics/$f)"
    done >/out/stats-$1
}
finish() {
    mark end
    dmesg >/out/dmesg.txt
    ls -l /out >/out/ls.txt
    if [ -b /dev/vda ]; then
        tar -cf /dev/vda -C /out . && log "results written to /dev/vda"
    else
        log "no /dev/vda: results lost"
    fi
    sync
    poweroff -f
}
fail() {
    log "FAIL: $*"
    echo "$*" >>/out/vm-failed
    finish
}
# Wait up to $2 seconds for process $1 to end, then kill it; its exit status in /out/$3.rc.
wait_or_kill() {
    i=0
    while kill -0 "$1" 2>/dev/null && [ $i -lt $(($2 * 10)) ]; do
        usleep 100000
        i=$((i + 1))
    done
    if kill -0 "$1" 2>/dev/null; then
        log "$3 still running after $2 s: killed"
        echo killed >>/out/$3.note
        kill "$1"
    fi
    wait "$1"
    echo $? >/out/$3.rc
}

# Wait up to 10 s until $1 CAN_RAW sockets listen on vcan0 (then 0.2 s more for their
# first read); the receivers in /proc/net/can/rcvlist_*, saved as /out/receivers-$2.
wait_receivers() {
    i=0
    # Frame receivers only: a socket that also asks for error frames is in rx_err too.
    while [ "$(cat /proc/net/can/rcvlist_all /proc/net/can/rcvlist_fil | grep -c '^ *vcan0 ')" -lt "$1" ] &&
        [ $i -lt 100 ]; do
        usleep 100000
        i=$((i + 1))
    done
    grep -H . /proc/net/can/rcvlist_* >/out/receivers-$2 2>&1
    usleep 200000
}

mark boot
for m in $(cat /modules/order); do
    insmod /modules/$m.ko || fail "insmod $m"
done
i=0
while [ ! -b /dev/vda ] && [ $i -lt 50 ]; do usleep 100000; i=$((i + 1)); done
[ -b /dev/vda ] || fail "no /dev/vda after loading virtio_blk"
ip link add dev vcan0 type vcan || fail "ip link add dev vcan0 type vcan"
ip link set up vcan0 || fail "ip link set up vcan0"
log "modules loaded, vcan0 up"
cat /proc/version >/out/version
cangen -h >/out/cangen-help.txt 2>&1
mark modules

# 1. capture: cangen as fast as it goes, candump and shocklog capture listening.
stats before-capture
candump -d -r 8388608 -L -n "$FRAMES" vcan0 >/out/candump.log 2>/out/candump.err &
candump_pid=$!
if [ "$SKIP_SHOCKLOG" != 1 ]; then
    shocklog capture --iface vcan0 --out /out/cap.mcap --candump /out/cap.log \
        --frames "$FRAMES" --no-live >/out/capture.out 2>/out/capture.err &
    capture_pid=$!
    wait_receivers 2 capture
else
    wait_receivers 1 capture
fi
mark cangen-start
cangen vcan0 -g 0 -p 10 -n "$FRAMES" -I 123 -L 8 -D i >/out/cangen.out 2>&1
echo $? >/out/cangen.rc
mark cangen-end
wait_or_kill $candump_pid 20 candump
[ "$SKIP_SHOCKLOG" != 1 ] && wait_or_kill $capture_pid 30 capture
mark capture-end
stats after-capture
log "capture: cangen $(cat /out/cangen.rc), candump $(cat /out/candump.rc), capture $(cat /out/capture.rc 2>/dev/null)"

# 2. replay round trips: canplayer (the reference) and shocklog replay, into candump.
replay_into_candump() { # NAME FRAMES COMMAND...
    name=$1 n=$2
    shift 2
    stats before-$name
    candump -d -r 8388608 -L -n "$n" vcan0 >/out/$name-candump.log 2>/out/$name-candump.err &
    pid=$!
    wait_receivers 1 $name
    mark $name-start
    "$@" >/out/$name.out 2>/out/$name.err
    echo $? >/out/$name.rc
    mark $name-end
    # A replay that failed sends nothing more: do not wait long for candump.
    if [ "$(cat /out/$name.rc)" = 0 ]; then limit=20; else limit=2; fi
    wait_or_kill $pid $limit $name-candump
    stats after-$name
    log "$name: exit $(cat /out/$name.rc), candump $(cat /out/$name-candump.rc)"
}
replay_into_candump canplayer "$FRAMES" canplayer -t -I /out/candump.log
if [ "$SKIP_SHOCKLOG" != 1 ]; then
    replay_into_candump replay "$FRAMES" shocklog replay /out/cap.log --iface vcan0 --speed 0
    replay_into_candump timed "$TIMED_FRAMES" shocklog replay /timed.log --iface vcan0 --speed 1

    # 3. SIGKILL during capture: the file must stay readable up to the last chunk.
    shocklog capture --iface vcan0 --out /out/killed.mcap --no-live \
        >/out/killed.out 2>/out/killed.err &
    capture_pid=$!
    wait_receivers 1 kill
    stats before-kill
    mark kill-cangen-start
    cangen vcan0 -g 1 -n 3000 -I 124 -L 8 -D i >/out/kill-cangen.out 2>&1 &
    cangen_pid=$!
    sleep 3
    kill -9 $capture_pid
    mark kill
    stats at-kill
    wait $capture_pid
    echo $? >/out/killed.rc
    wait_or_kill $cangen_pid 10 kill-cangen
    sync
    log "kill: capture exit $(cat /out/killed.rc) after $(($(grep tx_packets /out/stats-at-kill | cut -d= -f2) - $(grep tx_packets /out/stats-before-kill | cut -d= -f2))) frames sent"

    # 4. The bus goes away mid-capture: the capture ends by itself with a complete file.
    shocklog capture --iface vcan0 --out /out/busdown.mcap --no-live \
        >/out/busdown.out 2>/out/busdown.err &
    capture_pid=$!
    wait_receivers 1 busdown
    cangen vcan0 -g 1 -n 1000 -I 125 -L 8 -D i >/out/busdown-cangen.out 2>&1 &
    cangen_pid=$!
    sleep 1.5
    ip link set vcan0 down
    wait_or_kill $capture_pid 10 busdown-capture
    cp /out/busdown-capture.rc /out/busdown.rc
    wait_or_kill $cangen_pid 5 busdown-cangen
    sync
    log "busdown: capture exit $(cat /out/busdown.rc)"
fi
finish
INIT
chmod +x "$root/init"

(cd "$root" && find . | LC_ALL=C sort | cpio -o -H newc --quiet) >"$work/initramfs.cpio"
# Uncompressed: decompressing 30 MB under TCG costs seconds, copying it costs nothing.
disk=$work/results.img
truncate -s 256M "$disk"

# --- boot -------------------------------------------------------------------------------
say "booting $kver under qemu (TCG), $FRAMES frames$([[ $SKIP_SHOCKLOG == 1 ]] && echo ', shocklog steps skipped')"
boot_start=$(date +%s.%N)
vm_rc=0
timeout "$VM_TIMEOUT" qemu-system-x86_64 -accel tcg -cpu max -m "$VM_MEM" -smp "$VM_CPUS" \
    -nographic -no-reboot -nic none \
    -kernel "$cache/vmlinuz" -initrd "$work/initramfs.cpio" \
    -append "console=ttyS0 quiet panic=-1" \
    -drive "file=$disk,format=raw,if=virtio" \
    </dev/null >"$work/console.log" 2>&1 || vm_rc=$?
vm_seconds=$(awk -v a="$boot_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
tr -d '\r' <"$work/console.log" | sed -n 's/.*\(vcan: \)/\1/p' >&2
if [[ $vm_rc == 124 ]]; then
    tail -n 30 "$work/console.log" >&2
    die "the VM did not power off within ${VM_TIMEOUT} s (VCAN_TIMEOUT); console tail above"
elif [[ $vm_rc != 0 ]]; then
    tail -n 30 "$work/console.log" >&2
    die "qemu exited with $vm_rc; console tail above"
fi

out=$work/out
mkdir -p "$out"
if ! tar -xf "$disk" -C "$out" 2>"$work/tar.err"; then
    tail -n 30 "$work/console.log" >&2
    die "no results on the VM's disk ($(head -c 200 "$work/tar.err")); console tail above"
fi
cp "$work/console.log" "$out/console.log"
if [[ -n ${VCAN_KEEP:-} ]]; then
    mkdir -p "$VCAN_KEEP"
    cp -r "$out"/. "$VCAN_KEEP"/
    say "results kept in $VCAN_KEEP"
fi

# --- checks -----------------------------------------------------------------------------
passed=0
failed=0
check() { # NAME OK(0/1) DETAIL
    if [[ $2 == 0 ]]; then
        passed=$((passed + 1))
        printf 'ok    %s: %s\n' "$1" "$3"
    else
        failed=$((failed + 1))
        printf 'FAIL  %s: %s\n' "$1" "$3"
    fi
}
is() { [[ $1 == "$2" ]] && echo 0 || echo 1; }
field() { awk -F= -v k="$2" '$1 == k { print $2 }' "$out/$1" 2>/dev/null; }
delta() { echo $(($(field "stats-$2" "$3") - $(field "stats-$1" "$3"))); }
t() { field times "$1"; }
span() { awk -v a="$(t "$1")" -v b="$(t "$2")" 'BEGIN { printf "%.2f", b - a }'; }
frames_of() { grep '^(' "$out/$1" | cut -d' ' -f3; } # ID#DATA in order, no time, no iface
count_frames() { if [[ -f $out/$1 ]]; then grep -c '^(' "$out/$1" || true; else echo 0; fi; }
drops_of() { if [[ -f $out/$1 ]]; then grep -c DROPCOUNT "$out/$1" || true; else echo 0; fi; }
# Frames per second between a candump log's first and last timestamp.
rate_of() {
    awk -F'[()]' '/^\(/ { if (n == 0) first = $2; last = $2; n++ }
        END { if (n > 1 && last > first) printf "%.0f", (n - 1) / (last - first); else print "n/a" }' "$out/$1"
}
first_diff() { # A B: the first line where two frame lists differ
    diff <(frames_of "$1") <(frames_of "$2") | head -n 3 | tr '\n' ' '
}
same_frames() { # NAME A B
    if [[ ! -s $out/$2 || ! -s $out/$3 ]]; then
        check "$1" 1 "\`$2\` or \`$3\` missing or empty"
    elif cmp -s <(frames_of "$2") <(frames_of "$3"); then
        check "$1" 0 "$(count_frames "$3") frames, IDs and data equal in order"
    else
        check "$1" 1 "\`$3\` ($(count_frames "$3") frames) differs from \`$2\` ($(count_frames "$2")): $(first_diff "$2" "$3")"
    fi
}
inspect_json() { # FILE -> "exit frames" of shocklog inspect --json on the host
    local rc=0 json
    json=$("$SHOCKLOG" inspect "$out/$1" --json 2>"$work/inspect-$1.err") || rc=$?
    printf '%s' "$json" | python3 -c '
import json, sys
try:
    print(json.load(sys.stdin)["stats"]["frames"])
except Exception:
    print("no")' | sed "s/^/$rc /"
}

if [[ -f $out/vm-failed ]]; then
    check "vm" 1 "$(cat "$out/vm-failed")"
else
    check "vm" 0 "$(cut -d' ' -f1-3 "$out/version"), modules $(tr '\n' ' ' <"$cache/modules/order")loaded, vcan0 up"
fi

echo "-- capture: cangen -g 0 -p 10 -n $FRAMES -I 123 -L 8 -D i"
check "cangen" "$(is "$(cat "$out/cangen.rc" 2>/dev/null)" 0)" "exit $(cat "$out/cangen.rc" 2>/dev/null), $(span cangen-start cangen-end) s"
n=$(count_frames candump.log)
check "candump" "$(is "$n/$(drops_of candump.log)/$(cat "$out/candump.rc" 2>/dev/null)" "$FRAMES/0/0")" \
    "$n of $FRAMES frames, $(drops_of candump.log) drop reports, exit $(cat "$out/candump.rc" 2>/dev/null), $(rate_of candump.log) frames/s"
tx=$(delta before-capture after-capture tx_packets)
rx=$(delta before-capture after-capture rx_packets)
dropped=$(($(delta before-capture after-capture tx_dropped) + $(delta before-capture after-capture rx_dropped)))
check "vcan0 statistics" "$(is "$tx/$rx/$dropped" "$FRAMES/$FRAMES/0")" "tx_packets +$tx, rx_packets +$rx, dropped +$dropped"

if [[ $SKIP_SHOCKLOG != 1 ]]; then
    rc=$(cat "$out/capture.rc" 2>/dev/null || echo none)
    check "shocklog capture" "$(is "$rc" 0)" "exit $rc$(
        [[ -s $out/capture.err ]] && printf ', stderr: %s' "$(head -c 300 "$out/capture.err" | tr '\n' ' ')"
    )"
    [[ -s $out/capture.out ]] && echo "      capture's report: $(tr '\t\n' '  ' <"$out/capture.out")"
    n=$(count_frames cap.log)
    check "capture --candump" "$(is "$n" "$FRAMES")" "$n of $FRAMES frames in cap.log"
    same_frames "capture = candump" candump.log cap.log
    read -r rc n < <(inspect_json cap.mcap)
    check "capture MCAP" "$(is "$rc/$n" "0/$FRAMES")" "shocklog inspect cap.mcap: exit $rc, $n frames ($(stat -c %s "$out/cap.mcap" 2>/dev/null || echo 0) bytes)"
fi

echo "-- replay round trips"
same_frames "canplayer -t -> candump" candump.log canplayer-candump.log
echo "      canplayer: $(span canplayer-start canplayer-end) s, $(rate_of canplayer-candump.log) frames/s"
if [[ $SKIP_SHOCKLOG != 1 ]]; then
    rc=$(cat "$out/replay.rc" 2>/dev/null || echo none)
    check "shocklog replay --speed 0" "$(is "$rc" 0)" "exit $rc, $(span replay-start replay-end) s, $(rate_of replay-candump.log) frames/s"
    same_frames "replay -> candump" cap.log replay-candump.log
    rc=$(cat "$out/timed.rc" 2>/dev/null || echo none)
    # The log spans 1.99 s from its first to its last frame; allow 5% and 50 ms of jitter.
    timed_span=$(awk -F'[()]' '/^\(/ { if (!n++) f = $2; l = $2 } END { printf "%.3f", l - f }' "$out/timed-candump.log")
    check "shocklog replay --speed 1" \
        "$(awk -v s="$timed_span" -v rc="$rc" 'BEGIN { print (rc == 0 && s > 1.99 * 0.95 - 0.05 && s < 1.99 * 1.05 + 0.05) ? 0 : 1 }')" \
        "exit $rc, first to last frame $timed_span s on the bus for 1.990 s in the log, command $(span timed-start timed-end) s"
    cp "$root/timed.log" "$out/timed.log"
    same_frames "timed replay -> candump" timed.log timed-candump.log

    echo "-- SIGKILL during capture (cangen -g 1 -n 3000, kill -9 after 3 s)"
    sent=$(delta before-kill at-kill tx_packets)
    kill_s=$(span kill-cangen-start kill)
    read -r rc n < <(inspect_json killed.mcap)
    # At most the chunk being filled (one second of frames) may be lost; 25% margin.
    allowed=$(awk -v s="$sent" -v t="$kill_s" 'BEGIN { printf "%d", (t > 0 ? s / t : s) * 1.25 + 10 }')
    lost=$((sent - ${n//no/0}))
    check "inspect killed.mcap" \
        "$([[ $rc == 3 && $n != no && $n -gt 0 && $lost -le $allowed ]] && echo 0 || echo 1)" \
        "exit $rc (3 expected: no footer), $n frames read of $sent sent before the kill ($lost lost, at most $allowed allowed)$(
            [[ $rc != 3 ]] && printf ', stderr: %s' "$(head -c 300 "$work/inspect-killed.mcap.err" | tr '\n' ' ')"
        )"
fi

if [[ $SKIP_SHOCKLOG != 1 ]]; then
    echo "-- the bus goes down mid-capture (ip link set vcan0 down after 1.5 s)"
    rc=$(cat "$out/busdown.rc" 2>/dev/null || echo none)
    read -r irc n < <(inspect_json busdown.mcap)
    check "capture ends when vcan0 goes down" \
        "$([[ $rc == 3 && $irc == 0 && $n != no && $n -gt 0 ]] && echo 0 || echo 1)" \
        "capture exit $rc (3 expected), inspect busdown.mcap exit $irc (0: a complete file), $n frames; stderr: $(head -c 200 "$out/busdown.err" | tr '\n' ' ')"
fi

echo "-- timings: VM $vm_seconds s (kernel boot $(t boot) s, modules and vcan0 $(span boot modules) s, tests $(span modules end) s), whole script $(elapsed) s"
echo "$passed passed, $failed failed"
[[ $failed == 0 ]]
