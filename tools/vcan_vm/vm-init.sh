#!/bin/busybox sh
# /init of the tools/vcan-vm initramfs (busybox-static), PID 1 in the guest. The host side is tools/vcan-vm.
# virtio-9p tags: ctl (the run's control directory, read-write), root (the host's /, read-only), rw0..rwN (writable host
# directories, mounted at the same path). Serial ports: ttyS0 kernel console, ttyS1 command stdout, ttyS2 stderr.
/bin/busybox mkdir -p /bin /proc /sys /dev /newroot /ctl
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev

die() {
  echo "vcan-vm init: FATAL: $*" > /dev/ttyS0
  [ -d /ctl/. ] && echo "$*" > /ctl/init-error
  sync
  poweroff -f
  sleep 10
  exit 1
}
log() { [ -n "$VCANVM_VERBOSE" ] && echo "vcan-vm init: $*" > /dev/ttyS0; }

# No modules.dep in the kernel package: setup.sh wrote the load order (dependencies first).
for m in $(cat /lib/vcanvm/order); do
  insmod /lib/vcanvm/$m.ko || die "insmod $m failed"
done

O9=trans=virtio,version=9p2000.L,msize=512000
mount -t 9p -o $O9,cache=none ctl /ctl || die "mount ctl"
. /ctl/config || die "no /ctl/config"
log "modules loaded, $(cut -d' ' -f1 /proc/uptime) s"

# cache=loose: the host root is read-only for the guest and does not change under it during a run.
mount -t 9p -o $O9,ro,cache=loose root /newroot || die "mount host root"
N=/newroot
mount -t proc proc $N/proc || die "mount proc"
mount -t sysfs sysfs $N/sys
mount -t devtmpfs devtmpfs $N/dev
mkdir -p $N/dev/pts $N/dev/shm
mount -t devpts -o gid=5,mode=620,ptmxmode=666 devpts $N/dev/pts
mount -t tmpfs -o mode=1777 tmpfs $N/dev/shm
mount -t tmpfs -o mode=1777 tmpfs $N/tmp || die "tmpfs /tmp"
mount -t tmpfs -o mode=755 tmpfs $N/run
[ -d $N/var/tmp ] && mount -t tmpfs -o mode=1777 tmpfs $N/var/tmp
mkdir -p $N/run/vcanvm && mount --bind /ctl $N/run/vcanvm
# Writable host directories at their host paths (parents before children: the host sorted them). cache=mmap: the host
# may read the files right after the run, so nothing may stay in a guest-side cache.
i=0
while [ $i -lt "${RW_COUNT:-0}" ]; do
  eval p=\$RW_$i
  mkdir -p "$N$p" 2> /dev/null
  mount -t 9p -o $O9,cache=mmap rw$i "$N$p" || die "mount rw$i at $p"
  i=$((i + 1))
done

ip link set lo up
for ifc in ${VCAN_IFACES:-vcan0}; do
  ip link add dev "$ifc" type vcan || die "ip link add $ifc"
  ip link set up "$ifc" || die "ip link set up $ifc"
done
cut -d' ' -f1 /proc/uptime > /ctl/uptime-at-start
log "ready, $(cat /ctl/uptime-at-start) s"

# raw: no \n -> \r\n and no echo, so the bytes arrive on the host as the command wrote them.
stty -F /dev/ttyS1 raw -echo 2> /dev/null
stty -F /dev/ttyS2 raw -echo 2> /dev/null
# env -i: the command gets exactly the host's exported environment (cmd.sh sources it), nothing of this init's.
chroot $N /usr/bin/env -i /bin/bash /run/vcanvm/cmd.sh < /dev/null > /dev/ttyS1 2> /dev/ttyS2
rc=$?
# A tty write returns once the bytes are buffered, not sent: wait for the UARTs to drain before powering off
# (stty sets the attributes with TCSADRAIN).
stty -F /dev/ttyS1 raw -echo 2> /dev/null
stty -F /dev/ttyS2 raw -echo 2> /dev/null
cut -d' ' -f1 /proc/uptime > /ctl/uptime-at-end
echo $rc > /ctl/rc
sync
poweroff -f
sleep 10
