#!/usr/bin/env bash
# shellcheck disable=SC2317  # (functions called only from traps)
# Run the project's test suite on another Debian release, in a chroot.
#
#   scripts/chroot-test.sh RELEASE           e.g. trixie (Debian 13) or bookworm (Debian 12)
#   scripts/chroot-test.sh --clean RELEASE   delete the cached chroot of RELEASE, safely
#
# The first run builds a root file system of RELEASE with debootstrap (minbase) under
# .cache/chroot-RELEASE (git-ignored) and installs in it, with apt, the Makefile's DEB_PACKAGES plus
# make and ca-certificates. The build goes to .cache/chroot-RELEASE.partial and is renamed only when
# complete, so an interrupted build is never taken for a finished one. The installed list is kept in
# the chroot's /.biofilm-packages; when the Makefile's list changes, the next run installs it again.
#
# Each run (in a private mount namespace where unshare allows it) bind-mounts /proc, /sys, /dev,
# /dev/pts, /dev/shm and the working tree (at /src), copies
# /etc/resolv.conf, prints the release and the dolfinx version inside, runs
# `make test VENV=.venv-RELEASE` in /src with a clean environment (PATH, HOME=/root, LANG=C.UTF-8,
# TERM; CI and PYTEST_ARGS passed through when set), unmounts everything it mounted in reverse order
# (trap on EXIT/INT/TERM/HUP) and exits with the test suite's status.
#
# Runs as root; re-runs itself under sudo otherwise. One run per release at a time (flock).
# Environment: PYTEST_ARGS, CI (passed through); DEBIAN_MIRROR, DEBIAN_SECURITY_MIRROR (optional).
set -euo pipefail

script=$(readlink -f "${BASH_SOURCE[0]}")
repo=$(cd "$(dirname "$script")/.." && pwd -P)

if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "chroot-test: error: needs root (or sudo)" >&2; exit 1; }
  keep=()
  for v in CI PYTEST_ARGS TERM DEBIAN_MIRROR DEBIAN_SECURITY_MIRROR; do
    if [ -n "${!v+x}" ]; then keep+=("$v=${!v}"); fi
  done
  exec sudo -- env "${keep[@]}" bash "$script" "$@"
fi

# Everything below runs in a mount namespace of its own: the bind mounts exist only inside it and
# vanish with its last process, also when this script is killed with SIGKILL before its trap can
# unmount them (a bind of /dev left on the host under a deletable tree lets `rm -rf` of that tree
# delete the host's device nodes).
if [ -z "${BIOFILM_CHROOT_NAMESPACE:-}" ] && command -v unshare >/dev/null \
    && unshare --mount --propagation private true 2>/dev/null; then
  export BIOFILM_CHROOT_NAMESPACE=1
  exec unshare --mount --propagation private -- bash "$script" "$@"
fi

usage() { echo "usage: $0 [--clean] RELEASE   (e.g. trixie, bookworm)" >&2; exit 2; }
clean=0
if [ "${1:-}" = "--clean" ]; then clean=1; shift; fi
[ $# -eq 1 ] || usage
release=$1
[[ $release =~ ^[a-z][a-z0-9-]*$ ]] || usage

export PATH="$PATH:/usr/local/sbin:/usr/sbin:/sbin"
mirror=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
security_mirror=${DEBIAN_SECURITY_MIRROR:-http://deb.debian.org/debian-security}
chroot_path=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin

cache=$repo/.cache
root=$cache/chroot-$release
partial=$cache/chroot-$release.partial
buildlog=$cache/chroot-$release.build.log
stamp_name=.biofilm-packages

exec 8>&2   # the script's stderr, also from traps that fire inside a redirected command
log() { printf 'chroot-test[%s]: %s\n' "$release" "$*" >&8; }
die() { log "error: $*"; exit 1; }

# Mount tables escape blanks; a path with any would not be matched reliably, so refuse it.
case $repo in *[[:space:]]*) die "the repository path contains white space: $repo" ;; esac

# ---------------------------------------------------------------- mounts and cleanup
mounted=()   # mount points this run made, in order
locked=0     # 1 once this run holds the release's lock
lockpid=""   # pid of a flock still waiting for it
child=""     # pid (= process group) of the running build or test command

mounts_under() {  # mount points at or below $1, deepest first
  findmnt -rn -o TARGET | awk -v d="$1" '$0 == d || index($0, d "/") == 1' | sort -r
}

umount_one() {
  umount "$1" 2>/dev/null && return 0
  log "umount $1 failed (busy?); detaching it lazily"
  umount -l "$1"
}

unmount_ours() {  # what this run mounted, in reverse order
  local i t
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do
    t=${mounted[i]}
    if mountpoint -q "$t"; then umount_one "$t" || log "could not unmount $t"; fi
  done
  mounted=()
}

unmount_stale() {  # leftovers of a run that was killed before its trap could run
  local t
  for t in $(mounts_under "$1"); do
    log "unmounting stale mount $t"
    umount_one "$t" || true
  done
  [ -z "$(mounts_under "$1")" ]
}

bind() {  # bind SRC DST: DST must lie inside the cache; kept private so nothing propagates back
  local src=$1 dst=$2
  case $dst in "$cache"/chroot-*/?*) ;; *) die "refusing to mount on $dst" ;; esac
  [ -d "$dst" ] || mkdir -p "$dst"
  mount --bind "$src" "$dst"
  mounted+=("$dst")
  mount --make-private "$dst"
}

mount_all() {  # mount_all ROOT [with-src]
  local r=$1
  bind /proc "$r/proc"
  bind /sys "$r/sys"
  bind /dev "$r/dev"
  bind /dev/pts "$r/dev/pts"
  bind /dev/shm "$r/dev/shm"
  if [ "${2:-}" = with-src ]; then bind "$repo" "$r/src"; fi
  # Copy, never write through a symlink the chroot may have there (its target would be the host's).
  rm -f "$r/etc/resolv.conf"
  if [ -e /etc/resolv.conf ]; then cp -L /etc/resolv.conf "$r/etc/resolv.conf"; fi
}

group_alive() {  # any live (non-zombie) process left in the session/process group $1
  local live
  # shellcheck disable=SC2009  # by session id, which pgrep -s does not tell apart from zombies
  live=$(ps -o stat= --sid "$1" 2>/dev/null | grep -v '^ *Z' || true)
  [ -n "$live" ]
}

stop_child() {  # TERM the command's whole process group, KILL it after 10 s, reap it
  [ -n "$child" ] || return 0
  log "stopping the running command (process group $child)"
  kill -TERM -- "-$child" 2>/dev/null || true
  local n=0
  while group_alive "$child" && [ "$n" -lt 20 ]; do sleep 0.5; n=$((n + 1)); done
  if group_alive "$child"; then
    log "still running after 10 s; sending KILL"
    kill -KILL -- "-$child" 2>/dev/null || true
  fi
  wait "$child" 2>/dev/null || true
  child=""
}

chroot_pids() {  # processes whose root directory is the chroot $1
  local p r
  for p in /proc/[0-9]*; do
    r=$(readlink "$p/root" 2>/dev/null) || continue
    if [ "$r" = "$1" ]; then echo "${p#/proc/}"; fi
  done
}

stop_chroot_procs() {  # anything still running inside chroot $1 (left behind by tests or apt)
  local pids n=0
  pids=$(chroot_pids "$1")
  [ -n "$pids" ] || return 0
  log "stopping processes still running in the chroot:" \
    "$(for p in $pids; do printf '%s(%s) ' "$p" "$(cat "/proc/$p/comm" 2>/dev/null)"; done)"
  # shellcheck disable=SC2086
  kill -TERM $pids 2>/dev/null || true
  while [ -n "$(chroot_pids "$1")" ] && [ "$n" -lt 20 ]; do sleep 0.5; n=$((n + 1)); done
  pids=$(chroot_pids "$1")
  # shellcheck disable=SC2086
  if [ -n "$pids" ]; then kill -KILL $pids 2>/dev/null || true; sleep 0.5; fi
}

stop_all() {  # the running command, then whatever it left in the chroots, then the mounts
  stop_child
  if [ "$locked" -eq 1 ]; then
    stop_chroot_procs "$root"
    stop_chroot_procs "$partial"
  fi
  unmount_ours
}

on_exit() {
  local rc=$?
  trap '' INT TERM HUP
  if [ -n "$lockpid" ]; then kill "$lockpid" 2>/dev/null || true; fi
  stop_all
  local left=""
  # Only with the lock held: before that, mounts there belong to another run.
  if [ "$locked" -eq 1 ]; then left=$(mounts_under "$root"; mounts_under "$partial"); fi
  if [ -n "$left" ]; then
    log "error: still mounted after cleanup:"; printf '  %s\n' "${left//$'\n'/$'\n'  }" >&8
    [ "$rc" -ne 0 ] || rc=1
  fi
  exit "$rc"
}
trap on_exit EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP

# Run a command in its own session and process group, so that a signal to this script can stop it
# and the mounts come off at once rather than when the command happens to finish.
run() {
  setsid --wait "$@" </dev/null &
  child=$!
  local rc=0
  wait "$child" || rc=$?
  child=""
  return "$rc"
}

# chroot_argv ROOT [VAR=value...] CMD...: sets $argv to the command line that runs CMD in the chroot
# with a clean environment: PATH, HOME=/root, LANG=C.UTF-8, TERM, CI when set, and the VAR=value given.
argv=()
chroot_argv() {
  local r=$1; shift
  argv=(chroot "$r" /usr/bin/env -i PATH="$chroot_path" HOME=/root LANG=C.UTF-8 TERM="${TERM:-dumb}")
  if [ -n "${CI+x}" ]; then argv+=("CI=$CI"); fi
  argv+=("$@")
}
in_chroot() { chroot_argv "$@"; "${argv[@]}"; }            # in the foreground (quick commands)
run_in_chroot() { chroot_argv "$@"; run "${argv[@]}"; }     # via run (long commands)

safe_remove() {  # delete a chroot directory only when nothing is mounted below it
  local d=$1
  case $d in "$cache"/chroot-?*) ;; *) die "refusing to delete $d" ;; esac
  [ -e "$d" ] || return 0
  unmount_stale "$d" || die "mounts remain under $d; not deleting it"
  [ -z "$(mounts_under "$d")" ] || die "mounts remain under $d; not deleting it"
  rm -rf --one-file-system -- "$d"
}

# ---------------------------------------------------------------- one run per release at a time
mkdir -p "$cache"
exec 9>"$cache/chroot-$release.lock"
if ! flock -n 9; then
  log "another run for $release holds $cache/chroot-$release.lock; waiting"
  flock 9 &   # in the background, so that a signal ends the wait at once
  lockpid=$!
  wait "$lockpid"
  lockpid=""
fi
locked=1
# We hold the lock: anything mounted under our directories was left by a killed run.
if [ -n "$(mounts_under "$root")" ]; then
  unmount_stale "$root" || die "cannot unmount stale mounts under $root"
fi

if [ "$clean" -eq 1 ]; then
  safe_remove "$partial"
  safe_remove "$root"
  rm -f "$buildlog"
  log "removed the cached chroot of $release"
  exit 0
fi

# ---------------------------------------------------------------- the package list, from the Makefile
pkgs=$(cd "$repo" && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s --no-print-directory print-deb-packages)
read -ra pkg_list <<<"$pkgs"
[ ${#pkg_list[@]} -gt 0 ] || die "make print-deb-packages printed nothing"
for p in "${pkg_list[@]}"; do
  [[ $p =~ ^[a-z0-9][a-z0-9+.-]+$ ]] || die "bad package name from the Makefile: '$p'"
done
wanted=$(printf '%s\n' "${pkg_list[@]}" make ca-certificates | sort -u)   # one a line: the stamp
mapfile -t wanted_list <<<"$wanted"

install_packages() {  # install_packages ROOT: the wanted list, with apt inside the chroot
  local r=$1
  log "apt-get install in the chroot: ${wanted_list[*]} (log: $buildlog)"
  run_in_chroot "$r" DEBIAN_FRONTEND=noninteractive apt-get update -q >>"$buildlog" 2>&1 \
    || { tail -n 30 "$buildlog" >&2; die "apt-get update failed in the chroot"; }
  run_in_chroot "$r" DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
    "${wanted_list[@]}" >>"$buildlog" 2>&1 \
    || { tail -n 30 "$buildlog" >&2; die "apt-get install failed in the chroot"; }
  run_in_chroot "$r" DEBIAN_FRONTEND=noninteractive apt-get clean >>"$buildlog" 2>&1 || true
  printf '%s\n' "$wanted" >"$r/$stamp_name.new"
  mv -f "$r/$stamp_name.new" "$r/$stamp_name"
}

# ---------------------------------------------------------------- build once
t0=$SECONDS
if [ ! -d "$root" ]; then
  command -v debootstrap >/dev/null || "$repo/scripts/ensure-debian-packages.sh" debootstrap
  safe_remove "$partial"    # an interrupted earlier build
  : >"$buildlog"
  log "building a $release root file system (debootstrap --variant=minbase) in $partial"
  log "this takes minutes; log: $buildlog"
  mkdir -p "$partial"
  run debootstrap --variant=minbase "$release" "$partial" "$mirror" >>"$buildlog" 2>&1 \
    || { tail -n 30 "$buildlog" >&2; die "debootstrap failed"; }
  {
    echo "deb $mirror $release main"
    case $release in
      sid | unstable | experimental) ;;
      *) echo "deb $mirror $release-updates main"
         echo "deb $security_mirror $release-security main" ;;
    esac
  } >"$partial/etc/apt/sources.list"
  printf '#!/bin/sh\n# no services are started in this chroot\nexit 101\n' >"$partial/usr/sbin/policy-rc.d"
  chmod 755 "$partial/usr/sbin/policy-rc.d"
  log "debootstrap done in $((SECONDS - t0)) s"
  mount_all "$partial"
  install_packages "$partial"
  stop_all
  [ -z "$(mounts_under "$partial")" ] || die "mounts remain under $partial"
  mv -T "$partial" "$root"
  log "chroot built in $((SECONDS - t0)) s: $root"
elif ! cmp -s <(printf '%s\n' "$wanted") "$root/$stamp_name"; then
  log "the package list changed since the chroot was built; installing"
  mount_all "$root"
  install_packages "$root"
  stop_all
  log "packages updated in $((SECONDS - t0)) s"
else
  log "reusing the cached chroot $root"
fi

# ---------------------------------------------------------------- test
mount_all "$root" with-src
venv=.venv-$release
debian_version=$(cat "$root/etc/debian_version")
py_version=$(in_chroot "$root" /usr/bin/python3 -c 'import platform; print(platform.python_version())' 2>&1) \
  || py_version="unknown ($py_version)"
dolfinx_version=$(in_chroot "$root" OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
  /usr/bin/python3 -c 'import dolfinx;print(dolfinx.__version__)' 2>&1) \
  || dolfinx_version="IMPORT FAILED: $(tail -n 1 <<<"$dolfinx_version")"
echo "=================================================================="
echo " Testing biofilm-mechanics on Debian $release ($debian_version) in a chroot"
echo "   chroot:  $root"
echo "   python:  $py_version    dolfinx: $dolfinx_version"
# shellcheck disable=SC2016
echo "   command: make test VENV=$venv${PYTEST_ARGS+ PYTEST_ARGS='$PYTEST_ARGS'}"
echo "=================================================================="
make_args=(test "VENV=$venv")
if [ -n "${PYTEST_ARGS+x}" ]; then make_args+=("PYTEST_ARGS=$PYTEST_ARGS"); fi
t1=$SECONDS
rc=0
run_in_chroot "$root" /bin/sh -c 'cd /src && exec make "$@"' sh "${make_args[@]}" || rc=$?
echo "=================================================================="
echo " Debian $release ($debian_version), dolfinx $dolfinx_version: make test exited $rc" \
  "after $((SECONDS - t1)) s (whole run $((SECONDS - t0)) s)"
echo "=================================================================="
exit "$rc"
