#!/usr/bin/env bash
# vmrun.sh - run ONE command inside a throw-away QEMU VM that boots Debian's PREEMPT_RT kernel
# (linux-image-rt-amd64) with SocketCAN: vcan0 and vcan1 up, mtu 72 (CAN FD capable).
#
#   scripts/vmrun.sh [options] -- COMMAND [ARGS...]
#     --kernel rt|std     PREEMPT_RT (default) or the standard Debian kernel
#     --cpus N            virtual CPUs (default 2)
#     --mem MiB           guest RAM (default 2048; also holds writes outside the work dir)
#     --accel auto|kvm|tcg  auto (default): hardware KVM if usable, else TCG emulation
#     --timeout S         kill the VM after S seconds (default 0: none); exit status 124 then
#     -v                  print the guest kernel console afterwards
#
# The guest sees the host's / read-only (virtio-9p) under a RAM overlay, so the host's binaries,
# libraries and /lib/modules are used as they are; the current directory is shared read-write at the
# SAME absolute path and is the command's cwd (CMake build trees keep working, outputs land on the
# host). The command runs as root with the caller's exported environment and stdin from /dev/null;
# its stdout and stderr are streamed back. The exit status is the command's; 125 means the VM itself
# failed (no status came back: the console tail is printed).
# Debian packages it needs are installed on first use with apt-get (idempotent; needs root).
# Timing inside the VM (TCG especially) is not representative: use it for functional tests only.
set -euo pipefail

readonly VM_FAIL=125
say() { echo "vmrun: $*" >&2; }
fail() { say "$*"; exit "$VM_FAIL"; }

# =====================================================================================
# Inside the guest (stage 2): PID 1 after switch_root into the overlay root.
# =====================================================================================
guest_main() {
  export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
  mount -t proc none /proc
  mount -t sysfs none /sys
  mount -t devtmpfs none /dev
  mkdir -p /dev/pts /dev/shm
  mount -t devpts none /dev/pts
  for d in /dev/shm /run /tmp; do mount -t tmpfs none "$d"; done
  local ctl=/run/vmrun p9=trans=virtio,version=9p2000.L,msize=262144
  mkdir -p "$ctl"
  mount -t 9p -o "$p9" vmctl "$ctl"
  # shellcheck disable=SC1091
  source "$ctl/job"                       # VMRUN_CWD, VMRUN_CMD and the caller's environment
  mkdir -p "$VMRUN_CWD"
  mount -t 9p -o "$p9,cache=mmap" vmwork "$VMRUN_CWD"
  hostname vmrun
  ip link set lo up
  modprobe -q -a can can_raw vcan || echo "vmrun: modprobe can/can_raw/vcan failed" >>"$ctl/stderr"
  local ifc
  for ifc in vcan0 vcan1; do
    ip link add dev "$ifc" type vcan && ip link set dev "$ifc" mtu 72 && ip link set dev "$ifc" up \
      || echo "vmrun: could not set up $ifc" >>"$ctl/stderr"
  done
  cut -d' ' -f1 /proc/uptime >"$ctl/ready"
  cd "$VMRUN_CWD"
  local rc=0
  "${VMRUN_CMD[@]}" </dev/null >>"$ctl/stdout" 2>>"$ctl/stderr" || rc=$?
  cd /
  echo "$rc" >"$ctl/status.tmp" && mv "$ctl/status.tmp" "$ctl/status"
  sync
  umount "$VMRUN_CWD" 2>/dev/null || true
  umount "$ctl" 2>/dev/null || true
  echo o >/proc/sysrq-trigger               # power off now
  sleep 30
}

if [[ ${1-} == --vmrun-guest ]]; then
  guest_main
  exit 0
fi

# =====================================================================================
# On the host
# =====================================================================================
kernel=rt cpus=2 mem=2048 accel=auto timeout_s=0 verbose=0
while (($#)); do
  case $1 in
    --kernel) kernel=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --mem) mem=$2; shift 2 ;;
    --accel) accel=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    -v) verbose=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0 ;;
    --) shift; break ;;
    *) say "unknown option '$1' (see --help)"; exit 2 ;;
  esac
done
(($# > 0)) || { say "no command given: scripts/vmrun.sh [options] -- COMMAND [ARGS...]"; exit 2; }
[[ $PWD != / ]] || fail "run from a work directory, not from /"
t_start=$(date +%s.%N)

case $kernel in
  rt) kernel_pkg=linux-image-rt-amd64 ;;
  std) kernel_pkg=linux-image-amd64 ;;
  *) fail "--kernel must be rt or std" ;;
esac

# --- Debian packages, installed once ---------------------------------------------------
need=(qemu-system-x86 "$kernel_pkg" busybox-static kmod iproute2 can-utils cpio)
absent=()
for p in "${need[@]}"; do
  [[ $(dpkg-query -W -f='${db:Status-Abbrev}' "$p" 2>/dev/null) == ii* ]] || absent+=("$p")
done
if ((${#absent[@]})); then
  say "installing Debian packages: ${absent[*]}"
  sudo=
  if ((EUID != 0)); then
    command -v sudo >/dev/null || fail "need root (or sudo) to install ${absent[*]}"
    sudo=sudo
  fi
  apt_install() {
    DEBIAN_FRONTEND=noninteractive $sudo apt-get -qq -o DPkg::Lock::Timeout=600 \
      install -y --no-install-recommends "${absent[@]}" >&2
  }
  apt_install || { $sudo apt-get -qq update >&2 && apt_install; } || fail "apt-get install failed"
fi

# --- kernel: the newest installed image of the flavour whose modules are present ----------
kver=
while read -r img; do
  v=${img#/boot/vmlinuz-}
  if [[ $kernel == rt ]]; then [[ $v == *-rt-amd64 ]] || continue
  else [[ $v == *-amd64 && $v != *-rt-* ]] || continue; fi
  [[ -d /lib/modules/$v ]] && kver=$v
done < <(ls -1v /boot/vmlinuz-* 2>/dev/null)
[[ -n $kver ]] || fail "no /boot/vmlinuz for '$kernel' with modules in /lib/modules (apt-get install $kernel_pkg)"

# --- acceleration ------------------------------------------------------------------------
hw_kvm() { [[ -r /dev/kvm && -w /dev/kvm ]] && { [[ -d /sys/module/kvm_intel ]] || [[ -d /sys/module/kvm_amd ]]; }; }
case $accel in
  auto) if hw_kvm; then accel=kvm; else
          accel=tcg
          say "hardware KVM not usable here (no /dev/kvm backed by kvm_intel/kvm_amd): TCG emulation, slow"
        fi ;;
  kvm) hw_kvm || fail "--accel kvm: /dev/kvm is missing or not hardware KVM (kvm_intel/kvm_amd)" ;;
  tcg) ;;
  *) fail "--accel must be auto, kvm or tcg" ;;
esac
if [[ $accel == kvm ]]; then qaccel=(-accel kvm -cpu host); else qaccel=(-accel tcg,thread=multi -cpu max); fi

# --- control directory: initramfs, job, output, status ---------------------------------------
ctl=$(mktemp -d "${TMPDIR:-/tmp}/vmrun.XXXXXX")
qpid= tailpids=()
cleanup() {
  [[ -n $qpid ]] && kill "$qpid" 2>/dev/null || true
  for p in "${tailpids[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$ctl"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Stage 1 (initramfs): busybox, the modules for virtio-pci + 9p + overlayfs, and an init that
# builds the overlay root and hands over to this script (visible read-only in the guest).
ird=$ctl/initramfs
mkdir -p "$ird/bin" "$ird/lib/mod"
cp /bin/busybox "$ird/bin/busybox"
modprobe -S "$kver" --show-depends -a virtio_pci 9pnet_virtio 9p overlay 2>/dev/null \
  | awk '$1 == "insmod" { print $2 }' | awk '!seen[$0]++' >"$ctl/modlist" \
  || fail "modprobe --show-depends failed for $kver"
while read -r m; do
  cp "$m" "$ird/lib/mod/"
  echo "${m##*/}" >>"$ird/lib/mod/load-order"
done <"$ctl/modlist"
cat >"$ird/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox mkdir -p /proc /dev /sys /host /ovl /root
/bin/busybox mount -t proc none /proc
/bin/busybox mount -t devtmpfs none /dev
for m in $(/bin/busybox cat /lib/mod/load-order); do /bin/busybox insmod "/lib/mod/$m" || true; done
/bin/busybox mount -t 9p -o ro,trans=virtio,version=9p2000.L,msize=262144,cache=loose hostfs /host \
  || { echo "vmrun-init: cannot mount the host root" >/dev/ttyS0; /bin/busybox poweroff -f; }
/bin/busybox mount -t tmpfs -o mode=0755 none /ovl
/bin/busybox mkdir -p /ovl/up /ovl/work
/bin/busybox mount -t overlay -o lowerdir=/host,upperdir=/ovl/up,workdir=/ovl/work none /root
/bin/busybox umount /proc /dev
exec /bin/busybox switch_root /root /bin/bash "$VMRUN_SELF" --vmrun-guest
INIT
chmod 0755 "$ird/init"
(cd "$ird" && find . -print | cpio --quiet -o -H newc) >"$ctl/initrd.img"

# The job: cwd, command and the caller's exported environment (less host-session variables).
{
  declare -px | grep -Ev '^declare -[^ ]+ (BASH[A-Z_]*|BASHOPTS|SHELLOPTS|SHLVL|PWD|OLDPWD|_|TMPDIR|HOSTNAME|DISPLAY|XDG_RUNTIME_DIR|SSH_[A-Z_]*|DBUS_[A-Z_]*)=' || true
  printf 'VMRUN_CWD=%q\n' "$PWD"
  printf 'VMRUN_CMD=('; printf '%q ' "$@"; printf ')\n'
} >"$ctl/job"
: >"$ctl/stdout"
: >"$ctl/stderr"

self=$(readlink -f "${BASH_SOURCE[0]}")
qemu-system-x86_64 "${qaccel[@]}" -smp "$cpus" -m "$mem" -nodefaults -no-user-config \
  -display none -no-reboot \
  -kernel "/boot/vmlinuz-$kver" -initrd "$ctl/initrd.img" \
  -append "console=ttyS0 quiet loglevel=4 panic=-1 mitigations=off VMRUN_SELF=$self" \
  -serial "file:$ctl/console.log" \
  -fsdev "local,id=hostfs,path=/,security_model=none,readonly=on,multidevs=remap" \
  -device virtio-9p-pci,fsdev=hostfs,mount_tag=hostfs \
  -fsdev "local,id=vmwork,path=${PWD//,/,,},security_model=none,multidevs=remap" \
  -device virtio-9p-pci,fsdev=vmwork,mount_tag=vmwork \
  -fsdev "local,id=vmctl,path=$ctl,security_model=none" \
  -device virtio-9p-pci,fsdev=vmctl,mount_tag=vmctl &
qpid=$!
# Stream the command's output while the VM runs.
tail -n +1 -s 0.2 -f --pid="$qpid" "$ctl/stdout" & tailpids+=($!)
tail -n +1 -s 0.2 -f --pid="$qpid" "$ctl/stderr" >&2 & tailpids+=($!)
if ((timeout_s > 0)); then
  ( trap 'kill "$sp" 2>/dev/null; exit 0' TERM
    sleep "$timeout_s" & sp=$!
    wait "$sp"
    kill "$qpid" 2>/dev/null && : >"$ctl/timed-out" && echo "vmrun: timeout after ${timeout_s}s, VM killed" >&2 ) &
  watchdog=$!
fi
qrc=0
wait "$qpid" || qrc=$?
qpid=
for p in "${tailpids[@]}"; do wait "$p" 2>/dev/null || true; done
tailpids=()
[[ -n ${watchdog-} ]] && kill "$watchdog" 2>/dev/null || true

t_end=$(date +%s.%N)
if [[ -s $ctl/ready ]]; then
  say "$(printf 'kernel %s (%s), guest ready after %ss, total %.1fs' "$kver" "$accel" "$(<"$ctl/ready")" \
    "$(awk -v a="$t_start" -v b="$t_end" 'BEGIN { print b - a }')")"
fi
((verbose)) && cat "$ctl/console.log" >&2
if [[ -s $ctl/status ]]; then
  exit "$(<"$ctl/status")"
fi
if [[ -e $ctl/timed-out ]]; then
  say "the command did not finish within --timeout ${timeout_s}s"
  exit 124
fi
say "the VM failed before the command finished (qemu status $qrc); kernel console tail:"
((verbose)) || tail -n 40 "$ctl/console.log" >&2
exit "$VM_FAIL"
