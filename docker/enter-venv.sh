#!/usr/bin/env bash
# Inside the environment (container or tree): make sure the checkout mounted at /mnt/src is
# the editable install of the venv, then run the command from the repository root.
set -euo pipefail
venv=${GIPSY_VENV:-/opt/gipsy-venv}
cd /mnt/src
stamp="$venv/.gipsy-editable-$(sha256sum pyproject.toml | cut -c1-16)"
if [ ! -e "$stamp" ]; then
  "$venv/bin/pip" install -q --disable-pip-version-check --no-build-isolation --no-deps -e /mnt/src >&2
  rm -f "$venv"/.gipsy-editable-*; touch "$stamp"
fi
export PATH="$venv/bin:$PATH"
exec "$@"
