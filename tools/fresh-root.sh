#!/bin/sh
# fresh-root.sh - prove the README's two commands on a fresh machine (make test-fresh).
#
#   sh tools/fresh-root.sh [COMMAND]
#
# Builds a throwaway Debian bookworm root holding exactly the packages a new machine of this
# project's kind has (tools/fresh/bookworm-base.txt), clones the committed HEAD of this
# checkout into it, bind-mounts ../shared (read-only) beside the clone, and runs COMMAND
# there as root (default: "make demo && make test", the README's two commands). Whatever
# the project needs beyond the base list must be installed by its own Makefile, so a package
# missing from PACKAGES fails here even when this machine has it installed.
#
# Only committed work is tested: the clone is of HEAD, as CI's is of main.
#
# What is cached, under PHX_FRESH_CACHE (default /var/cache/phx-fresh), and why that keeps
# the root fresh:
#   debs/             .deb files downloaded from the Debian archive, reused byte for byte;
#   base-HASH.tar     the base root built from the list (HASH: the checksum of the list, the
#                     mirrors and the recipe version), so that a rerun skips mmdebstrap. It
#                     holds no project step.
# Delete the folder to rebuild everything from the archive.
#
# Needs root, mmdebstrap and unshare (util-linux). The root lives in a private mount
# namespace (unshare -m), so its mounts vanish with it, however the run ends.
set -eu

here=$(cd "$(dirname "$0")/.." && pwd)
command=${1:-make demo && make test}
cache=${PHX_FRESH_CACHE:-/var/cache/phx-fresh}
list=$here/tools/fresh/bookworm-base.txt
shared=$(cd "$here/../shared" 2>/dev/null && pwd) || {
  echo "fresh-root.sh: ../shared (the test data) is missing beside $here" >&2
  exit 1
}
[ "$(id -u)" -eq 0 ] || { echo "fresh-root.sh: must run as root (chroot, mounts)" >&2; exit 1; }
command -v mmdebstrap >/dev/null || { echo "fresh-root.sh: mmdebstrap is missing (make deps-fresh)" >&2; exit 1; }

mirror_lines="deb http://deb.debian.org/debian bookworm main
deb http://deb.debian.org/debian bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main"

# Bump when the mmdebstrap call below changes what the base root holds.
recipe=1
hash=$( (cat "$list"; echo "$mirror_lines"; echo "$recipe") | sha256sum | cut -c1-16)
base=$cache/base-$hash.tar
mkdir -p "$cache/debs"
start=$(date +%s)
stamp() { echo "fresh-root.sh: $1 ($(($(date +%s) - start)) s)"; }

if [ ! -f "$base" ]; then
  stamp "building the base root from $(grep -vc '^#' "$list") packages"
  packages=$(grep -v '^#' "$list" | tr '\n' ',' | sed 's/,$//')
  # The debs pass through the cache both ways: in before apt runs, out after it.
  mmdebstrap --variant=apt --mode=root --format=tar --include="$packages" \
    --aptopt='Acquire::Languages "none"' \
    --skip=download/empty --skip=essential/unlink \
    --setup-hook="mkdir -p \"\$1/var/cache/apt/archives\"; find '$cache/debs' -name '*.deb' -exec cp -t \"\$1/var/cache/apt/archives/\" {} +" \
    --customize-hook="find \"\$1/var/cache/apt/archives\" -maxdepth 1 -name '*.deb' -exec cp -n -t '$cache/debs/' {} +; rm -f \"\$1\"/var/cache/apt/archives/*.deb" \
    bookworm "$base.part" "$mirror_lines"
  mv "$base.part" "$base"
  # Older bases of other lists are stale.
  find "$cache" -maxdepth 1 -name 'base-*.tar' ! -name "base-$hash.tar" -delete
fi

root=$(mktemp -d /var/tmp/phx-fresh.XXXXXX)
cleanup() { rm -rf "$root"; }
trap cleanup EXIT INT TERM
stamp "unpacking the base root into $root"
tar -C "$root" -xf "$base"
git clone -q --no-local "$here" "$root/work/phx"
mkdir -p "$root/work/shared" "$root/var/cache/apt/archives"
cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true

stamp "running: $command"
status=0
CI=${CI:-} unshare --mount --propagation private --fork sh -eu -c '
  root=$1 shared=$2 cache=$3 command=$4
  mount -t proc proc "$root/proc"
  mount --rbind /sys "$root/sys"
  mount --rbind /dev "$root/dev"
  mount -t tmpfs -o mode=1777 tmpfs "$root/dev/shm"
  mount -t tmpfs -o mode=1777 tmpfs "$root/tmp"
  mount --bind "$shared" "$root/work/shared"
  mount -o remount,bind,ro "$root/work/shared"
  mount --bind "$cache/debs" "$root/var/cache/apt/archives"
  exec chroot "$root" /usr/bin/env -i HOME=/root TERM=dumb LANG=C.UTF-8 CI="$CI" \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    /bin/bash -c "cd /work/phx && $command"
' fresh "$root" "$shared" "$cache" "$command" || status=$?
if [ "$status" -eq 0 ]; then
  stamp "passed in a fresh bookworm root: $command"
else
  stamp "FAILED (exit $status) in a fresh bookworm root: $command"
fi
exit "$status"
