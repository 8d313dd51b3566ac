#!/usr/bin/env bash
# Setup for tools/vcan-vm, idempotent (a no-op when everything is in place; tools/vcan-vm runs it before every run):
#  - installs VCAN_PACKAGES (tools/lib/deps.sh: qemu, can-utils, busybox-static, python3-can, ...), as root or with sudo;
#  - downloads (does not install) the Debian kernel package that linux-image-amd64 points at, in its -unsigned form,
#    and keeps only its vmlinuz and the 17 modules the guest needs (virtio-pci, 9p, can, can-raw, vcan, ...);
#  - extracts the uncompressed vmlinux from the vmlinuz (qemu boots it through the PVH entry: half the boot time);
#  - builds the initramfs: busybox-static, the modules, vm-init.sh as /init.
# usage: tools/vcan_vm/setup.sh CACHE_DIR        env: VCANVM_KPKG=linux-image-...-unsigned picks another kernel
# Result in CACHE_DIR: STAMP, vmlinux, vmlinuz, initrd.cpio.gz, kernel-<version>/ (about 85 MB in all).
set -euo pipefail
dir=${1:?usage: setup.sh CACHE_DIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/../lib/deps.sh"

ensure_packages "${VCAN_PACKAGES[@]}"

mkdir -p "$dir"
exec 9> "$dir/.lock"
flock 9 # one setup at a time; a second caller waits, then finds everything done

# What the initramfs is built from: a change in either file rebuilds it (the kernel stays cached).
inputs=$(cat "$here/setup.sh" "$here/vm-init.sh" /bin/busybox | sha256sum | cut -c1-16)
stamp_get() { sed -n "s/^$1=//p" "$dir/STAMP" 2> /dev/null || true; }
if [[ -f $dir/STAMP && -f $dir/vmlinuz && -f $dir/initrd.cpio.gz ]] && [[ $(stamp_get inputs) == "$inputs" ]] &&
  [[ -z ${VCANVM_KPKG:-} || $(stamp_get kpkg) == "$VCANVM_KPKG" ]]; then
  exit 0
fi
echo "vcan-vm setup: preparing the VM in $dir (once)"

# The kernel: the ABI package that linux-image-amd64 depends on (e.g. linux-image-6.1.0-58-amd64), in its -unsigned
# twin (the same kernel without the secure-boot wrapper). Not the cloud flavour: it has no CAN. A kernel already in the
# cache is kept (any 6.1 works); VCANVM_KPKG picks another.
kpkg=${VCANVM_KPKG:-$(stamp_get kpkg)}
if [[ -z $kpkg ]]; then
  abi() { apt-cache depends linux-image-amd64 2> /dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}'; }
  a=$(abi)
  if [[ -z $a ]]; then # no package lists yet (fresh machine)
    if [[ $(id -u) -eq 0 ]]; then apt-get update -q > /dev/null; else sudo apt-get update -q > /dev/null; fi
    a=$(abi)
  fi
  [[ -n $a ]] || { echo "vcan-vm setup: apt knows no linux-image-amd64 (not Debian?); set VCANVM_KPKG" >&2; exit 1; }
  kpkg=$a-unsigned
fi
kver=${kpkg#linux-image-}
kver=${kver%-unsigned}

work=$(mktemp -d "$dir/.setup.XXXXXX")
trap 'rm -rf "$work"' EXIT

# Load order, dependencies first (the package has no modules.dep; read from each module's depends=). vcan needs
# can-dev. Debian 12's modules are plain .ko.
MODS=(
  drivers/virtio/virtio_ring drivers/virtio/virtio
  drivers/virtio/virtio_pci_modern_dev drivers/virtio/virtio_pci_legacy_dev drivers/virtio/virtio_pci
  fs/netfs/netfs fs/fscache/fscache net/9p/9pnet net/9p/9pnet_virtio fs/9p/9p
  net/can/can net/can/can-raw net/can/can-bcm net/can/can-gw net/can/can-isotp
  drivers/net/can/dev/can-dev drivers/net/can/vcan
)
kx=$dir/kernel-$kver # the few files we need from the .deb (the .deb itself, ~70 MB, is not kept)
if [[ ! -f $kx/.complete ]]; then
  echo "vcan-vm setup: downloading $kpkg"
  (cd "$work" && apt-get download -q "$kpkg" 2>&1) | grep -v 'Download is performed unsandboxed' || true
  deb=$(ls "$work"/*.deb 2> /dev/null | head -1)
  [[ -n $deb ]] || { echo "vcan-vm setup: apt-get download $kpkg failed" >&2; exit 1; }
  members=("./boot/vmlinuz-$kver")
  for m in "${MODS[@]}"; do members+=("./lib/modules/$kver/kernel/$m.ko"); done
  rm -rf "$kx"
  mkdir -p "$kx"
  dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$kx" "${members[@]}"
  dpkg-deb -f "$deb" Version > "$kx/.version"
  rm -f "$deb"
  touch "$kx/.complete"
fi
for d in "$dir"/kernel-*; do [[ $d == "$kx" ]] || rm -rf "$d"; done # an older kernel

ir=$work/initramfs
mkdir -p "$ir"/{bin,proc,sys,dev,newroot,ctl,lib/vcanvm}
cp /bin/busybox "$ir/bin/busybox"
file_is_static() { ! LC_ALL=C readelf -l "$1" 2> /dev/null | grep -q 'INTERP'; }
if command -v readelf > /dev/null && ! file_is_static /bin/busybox; then
  echo "vcan-vm setup: /bin/busybox is not the static one (install busybox-static)" >&2
  exit 1
fi
for m in "${MODS[@]}"; do
  cp "$kx/lib/modules/$kver/kernel/$m.ko" "$ir/lib/vcanvm/"
  basename "$m" >> "$ir/lib/vcanvm/order"
done
install -m 755 "$here/vm-init.sh" "$ir/init"
(cd "$ir" && find . | LC_ALL=C sort | cpio -o -H newc --quiet -R 0:0) | gzip -1 > "$work/initrd.cpio.gz"

# The uncompressed ELF vmlinux is the bzImage's xz payload. Booting it through the PVH entry skips SeaBIOS' linuxboot
# and the in-guest decompressor: under TCG, 2.6-3.0 s instead of 5.5 s to the command. Debian's /usr/bin/python3
# (python3-can depends on it) always has lzma.
if [[ ! -f $dir/vmlinux || $(stamp_get kver) != "$kver" ]]; then
  rm -f "$dir/vmlinux"
  /usr/bin/python3 - "$kx/boot/vmlinuz-$kver" "$work/vmlinux" << 'PY' && mv -f "$work/vmlinux" "$dir/vmlinux" || true
import lzma, sys
data = open(sys.argv[1], "rb").read()
i = data.find(b"\xfd7zXZ\x00")
while i >= 0:
    try:
        out = lzma.LZMADecompressor(format=lzma.FORMAT_XZ).decompress(data[i:])
        if out[:4] == b"\x7fELF":
            open(sys.argv[2], "wb").write(out)
            sys.exit(0)
    except lzma.LZMAError:
        pass
    i = data.find(b"\xfd7zXZ\x00", i + 1)
sys.exit("vcan-vm setup: no vmlinux in the vmlinuz (the VM boots the bzImage, about 3 s slower)")
PY
fi
ln -sfn "kernel-$kver/boot/vmlinuz-$kver" "$dir/vmlinuz"
mv -f "$work/initrd.cpio.gz" "$dir/initrd.cpio.gz"
printf 'kpkg=%s\nkver=%s\nversion=%s\ninputs=%s\n' "$kpkg" "$kver" "$(cat "$kx/.version")" "$inputs" > "$dir/STAMP"
echo "vcan-vm setup: ready: $kpkg $(cat "$kx/.version") in $dir ($(du -sh "$dir" | cut -f1))"
