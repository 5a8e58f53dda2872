#!/usr/bin/env bash
# voltex against its peers (issue 21): VTK's FixedPoint CPU and GPU ray casters, pygfx's iso
# ray caster and voltex's IOS, on one volume, TF, view and step, each timed on an idle machine.
#
# Installs VTK and pygfx from PyPI into a local virtual environment (target/peers-venv,
# ignored by git; never a dependency of the crate), builds the release voltex (cargo
# rebuilds it only if something changed), then runs tools/bench/peers/peers.py with every argument given here.
#
#   bash tools/bench/peers/run.sh                       # the issue's 256^3 volume, 512^2
#   bash tools/bench/peers/run.sh --size 64 --viewport 128 --allow-load   # proof of function
#   bash tools/bench/peers/run.sh --volume head.raw --dims 256 256 113 --type u16 --endian big
#   bash tools/bench/peers/run.sh --help
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
venv="${PEERS_VENV:-$root/target/peers-venv}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"

# Pinned: the figures name these versions; change them here and in the README together.
pkgs=(vtk==9.7.2 pygfx==0.17.0 wgpu==0.32.0 rendercanvas==2.7.2 numpy==2.4.6 pillow==13.0.0)

py="${PYTHON:-python3}"
command -v "$py" >/dev/null || { echo "peers: error: $py not found (Python 3.9+ with venv is needed)" >&2; exit 2; }
if [ ! -x "$venv/bin/python" ]; then
    echo "peers: creating the virtual environment $venv" >&2
    "$py" -m venv "$venv" || { echo "peers: error: could not create $venv (python3-venv missing?)" >&2; exit 2; }
fi
stamp="$venv/.peers-pkgs"
if [ "$(cat "$stamp" 2>/dev/null)" != "${pkgs[*]}" ]; then
    echo "peers: installing ${pkgs[*]} into $venv" >&2
    "$venv/bin/pip" install --quiet --disable-pip-version-check "${pkgs[@]}" \
        || { echo "peers: error: pip could not install ${pkgs[*]} (is PyPI reachable?)" >&2; exit 2; }
    echo "${pkgs[*]}" > "$stamp"
fi

# The checkout's own voltex, built if anything changed since the last build (cargo decides;
# the shaders are embedded, so a binary from before a shader edit would time old shaders
# under the new commit's name). VOLTEX names another binary, used as it is.
if [ -n "${VOLTEX:-}" ]; then
    voltex="$VOLTEX"
else
    voltex="$root/target/release/voltex"
    echo "peers: building the release voltex (a no-op when it is up to date)" >&2
    (cd "$root" && cargo build --release --quiet --bin voltex) \
        || { echo "peers: error: cargo build --release failed" >&2; exit 2; }
fi

exec "$venv/bin/python" "$here/peers.py" --voltex "$voltex" "$@"
