#!/usr/bin/env bash
# Install the gipsy-cosim environment into the Debian trixie system this runs in
# (a container being built, or a debootstrap tree entered with chroot).
# Usage: install.sh PACKAGES_FILE VENV_DIR
# It installs every "apt" line with apt-get and every "pip" line into a venv made with
# --system-site-packages, so that the apt-installed dolfinx, petsc4py and mpi4py stay visible.
set -euo pipefail
list=${1:?usage: install.sh PACKAGES_FILE VENV_DIR}
venv=${2:?usage: install.sh PACKAGES_FILE VENV_DIR}

mapfile -t apt_pkgs < <(awk '$1 == "apt" {print $2}' "$list")
mapfile -t pip_pkgs < <(awk '$1 == "pip" {print $2}' "$list")

export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${apt_pkgs[@]}"
update-ca-certificates >/dev/null 2>&1 || true
apt-get clean
rm -rf /var/lib/apt/lists/*

python3 -m venv --system-site-packages "$venv"
if [ "${#pip_pkgs[@]}" -gt 0 ]; then
  "$venv/bin/pip" install -q --disable-pip-version-check "${pip_pkgs[@]}"
fi
# Smoke check: both engines load in one process.
"$venv/bin/python" - <<'PY'
import ctypes, dolfinx, mpi4py.MPI
ctypes.CDLL("libliggghts.so.3")
print(f"environment ready: dolfinx {dolfinx.__version__}, mpi4py {mpi4py.__version__}")
PY
