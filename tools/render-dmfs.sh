#!/usr/bin/env bash
# Thesis Fig 4.14's structure: every built-in DMF of the hypertexture effect (Sect. 4.3.3)
# on SphereDist, each rendered from assets/scenes/sphere-dist-fireball.toml with only the
# DMF, its soft region and frequency changed, into assets/evidence/dmf-<name>.png at 256^2.
# Usage: tools/render-dmfs.sh [voltex binary]  (default: target/release/voltex)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/voltex}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for dmf in none fireball fire electric-storm melt perlin-fire fur curly-fur; do
    r_o=0.42 frequency=4.0 leap=distance
    case $dmf in
        fur | curly-fur) r_o=0.5 frequency=60.0 ;;
        # They look the volume up again at a displaced point: leaping would not be exact.
        melt | perlin-fire) leap=off ;;
    esac
    sed -e "s/^dmf = .*/dmf = \"$dmf\"/" -e '/^frequency/d' -e '/^r_o/d' -e "s/^leaping = .*/leaping = \"$leap\"/" \
        assets/scenes/sphere-dist-fireball.toml > "$tmp/$dmf.toml"
    printf 'r_o = %s\nfrequency = %s\n' "$r_o" "$frequency" >> "$tmp/$dmf.toml"
    "$bin" render "$tmp/$dmf.toml" --set viewport.width=256 --set viewport.height=256 \
        -o "assets/evidence/dmf-$dmf.png" --validation off | grep -E '^wrote'
done
