#!/usr/bin/env bash
# docker/env.sh CMD...  -- run CMD from the repository root inside the gipsy-cosim environment.
#
# It takes the first of these that works, and says which one it took and why not the others:
#   1. native  : the engines (dolfinx and LIGGGHTS) already import here (inside the container,
#                or a Debian trixie / Ubuntu host with the packages of docker/packages.txt);
#   2. docker  : a Docker engine answers; the image is built from docker/Dockerfile;
#   3. tree    : as root, a Debian trixie tree built once with debootstrap, cached outside the
#                checkout and keyed by docker/packages.txt and docker/install.sh, entered with
#                chroot inside a private mount namespace (no mount outlives the command).
#                The checkout appears at /mnt/src and the host's /tmp at /tmp; nothing else
#                of the host is visible inside.
#
# Settings (environment): GIPSY_ENV=native|docker|tree forces a path;
# GIPSY_TREE_CACHE (default /var/cache/gipsy-cosim) holds the tree;
# GIPSY_DEBIAN_MIRROR (default http://deb.debian.org/debian).
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
if [ "$#" -eq 0 ]; then
  echo "usage: docker/env.sh CMD [ARGS...]" >&2
  exit 2
fi

say() { echo "[env.sh] $*" >&2; }
die() { echo "[env.sh] error: $*" >&2; exit 3; }
joined() { local IFS=';'; echo "${why[*]}" | sed 's/;/; /g'; }

key=$(cat docker/packages.txt docker/install.sh | sha256sum | cut -c1-16)
forced=${GIPSY_ENV:-}
why=()

# ---------------------------------------------------------------------------- 1. native
engines_import() {
  "${1:-python3}" - >/dev/null 2>&1 <<'PY'
import ctypes, dolfinx, mpi4py.MPI
ctypes.CDLL("libliggghts.so.3")
PY
}

run_native() {
  # Inside the container the venv is on PATH already. On a plain host, use (or make) a venv
  # with --system-site-packages, holding the project as an editable install.
  local py=python3
  if ! python3 -c "import gipsy_cosim" >/dev/null 2>&1; then
    local venv=${GIPSY_VENV:-$repo/.venv}
    if [ ! -x "$venv/bin/python" ]; then
      say "native: making venv $venv (--system-site-packages)"
      python3 -m venv --system-site-packages "$venv"
    fi
    if ! "$venv/bin/python" -c "import gipsy_cosim" >/dev/null 2>&1; then
      "$venv/bin/pip" install -q --disable-pip-version-check --no-build-isolation -e "$repo"
    fi
    export PATH="$venv/bin:$PATH"
    py="$venv/bin/python"
  fi
  "$py" -c "import gipsy_cosim" || die "native: gipsy_cosim does not import"
  exec "$@"
}

if [ -z "$forced" ] || [ "$forced" = native ]; then
  if engines_import python3 || { [ -x "$repo/.venv/bin/python" ] && engines_import "$repo/.venv/bin/python"; }; then
    say "path: native (dolfinx and LIGGGHTS import here)"
    run_native "$@"
  fi
  why+=("native: dolfinx 0.9 and libliggghts.so.3 do not both load with this host's python3")
  [ "$forced" = native ] && die "GIPSY_ENV=native, but ${why[-1]}"
fi

# ---------------------------------------------------------------------------- 2. docker
if [ -z "$forced" ] || [ "$forced" = docker ]; then
  if command -v docker >/dev/null 2>&1 && docker info >/dev/null 2>&1; then
    image="gipsy-cosim:$key"
    if ! docker image inspect "$image" >/dev/null 2>&1; then
      say "docker: building image $image"
      docker build -q -t "$image" -f docker/Dockerfile . >&2
    fi
    say "path: docker (image $image); not $(joined)"
    tty=(); [ -t 0 ] && tty=(-it)
    exec docker run --rm "${tty[@]}" -e CI -v "$repo:/mnt/src" -w /mnt/src "$image" \
      bash /mnt/src/docker/enter-venv.sh "$@"
  fi
  why+=("docker: no Docker engine answers ('docker info' failed or docker is absent)")
  [ "$forced" = docker ] && die "GIPSY_ENV=docker, but ${why[-1]}"
fi

# ---------------------------------------------------------------------------- 3. tree
[ -n "$forced" ] && [ "$forced" != tree ] && die "GIPSY_ENV must be native, docker or tree (given: $forced)"
[ "$(id -u)" -eq 0 ] || die "no usable path. $(joined); tree: needs root (to debootstrap and chroot), and you are $(id -un). Run as root, use Docker, or install the packages of docker/packages.txt on a Debian trixie host."

cache=${GIPSY_TREE_CACHE:-/var/cache/gipsy-cosim}
tree="$cache/trixie-$key"
mirror=${GIPSY_DEBIAN_MIRROR:-http://deb.debian.org/debian}
venv=/opt/gipsy-venv

build_tree() {
  command -v debootstrap >/dev/null 2>&1 || {
    say "tree: installing debootstrap on the host"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap >&2 \
      || die "tree: debootstrap is missing and 'apt-get install debootstrap' failed"
  }
  command -v unshare >/dev/null 2>&1 || die "tree: 'unshare' (util-linux) is missing"
  curl -fsS -o /dev/null --max-time 20 "$mirror/dists/trixie/Release" 2>/dev/null \
    || wget -q -O /dev/null --timeout=20 "$mirror/dists/trixie/Release" 2>/dev/null \
    || die "tree: the Debian archive $mirror is not reachable (needed once, to build the tree)"
  local tmp="$tree.partial.$$"
  rm -rf "$tmp"
  say "tree: building $tree (debootstrap trixie, then docker/install.sh); this is done once"
  local t0=$SECONDS
  debootstrap --variant=minbase trixie "$tmp" "$mirror" >"$cache/debootstrap-$key.log" 2>&1 \
    || { tail -5 "$cache/debootstrap-$key.log" >&2; die "tree: debootstrap failed (log: $cache/debootstrap-$key.log)"; }
  cp /etc/resolv.conf "$tmp/etc/resolv.conf"
  # Site-local CAs of the host (e.g. a TLS-inspecting egress proxy to PyPI) are trusted inside too;
  # install.sh's ca-certificates step folds them into the tree's bundle.
  if compgen -G "/usr/local/share/ca-certificates/*.crt" >/dev/null; then
    mkdir -p "$tmp/usr/local/share/ca-certificates"
    cp /usr/local/share/ca-certificates/*.crt "$tmp/usr/local/share/ca-certificates/"
  fi
  mkdir -p "$tmp/mnt/src" "$tmp/opt/gipsy-docker"
  cp docker/packages.txt docker/install.sh "$tmp/opt/gipsy-docker/"
  unshare --mount --propagation private bash -c '
    set -e; R=$1
    mount -t proc proc "$R/proc"; mount --rbind /dev "$R/dev"; mount --rbind /sys "$R/sys"
    chroot "$R" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root \
      bash /opt/gipsy-docker/install.sh /opt/gipsy-docker/packages.txt '"$venv"'
  ' _ "$tmp" >"$cache/install-$key.log" 2>&1 \
    || { tail -20 "$cache/install-$key.log" >&2; die "tree: install.sh failed (log: $cache/install-$key.log)"; }
  mv "$tmp" "$tree"
  say "tree: built in $((SECONDS - t0)) s"
}

mkdir -p "$cache"
exec 9>"$cache/lock-$key"
flock 9
[ -d "$tree" ] || build_tree
flock -u 9
# With GIPSY_ENV=tree the other paths were not tried, so there is no reason to give for them.
if [ "${#why[@]}" -gt 0 ]; then say "path: tree $tree; not $(joined)"; else say "path: tree $tree (GIPSY_ENV=tree)"; fi

# Pass through a small, known set of variables; everything else starts clean.
pass=(PATH="$venv/bin:/usr/local/bin:/usr/bin:/bin:/usr/sbin:/sbin" HOME=/root LANG=C.UTF-8
      OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader
      OMPI_MCA_rmaps_base_oversubscribe=1 GIPSY_ENV_PATH=tree)
for v in CI TERM GIPSY_KEEP_TMP GIPSY_DEBUG PYTEST_ADDOPTS OMP_NUM_THREADS PYTHONDONTWRITEBYTECODE; do
  [ -n "${!v:-}" ] && pass+=("$v=${!v}")
done

exec unshare --mount --propagation private bash -c '
  set -e; R=$1; src=$2; shift 2
  mount -t proc proc "$R/proc"; mount --rbind /dev "$R/dev"; mount --rbind /sys "$R/sys"
  mount --bind "$src" "$R/mnt/src"
  mount --bind /tmp "$R/tmp"        # so that --out /tmp/... is the host'"'"'s /tmp too
  exec chroot "$R" "$@"
' _ "$tree" "$repo" /usr/bin/env -i "${pass[@]}" bash /mnt/src/docker/enter-venv.sh "$@"
