#!/usr/bin/env bash
# Fetch the real volumes voltex renders (never committed; see ../shared/REFERENCE.md):
# - data/cranium.raw: head CT, 256 x 256 x 108 int16 Hounsfield units, little-endian,
#   spacing 0.957 x 0.957 x 1.5 mm, from Debian's invesalius-examples (GPL-2);
# - data/ch2.nii.gz: T1 MRI with scalp and skull, 181 x 217 x 181 uint8 NIfTI-1, 1 mm, from
#   Debian's mricron-data (BSD-3, MNI data).
# Idempotent: files whose sha256 matches are kept. Uses apt-get download (no root needed for
# the download itself) and dpkg-deb.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p data/cache

CT_SHA=d87fd5e6aaf2c4fdf4f3fe28ee3335192fc2464ed8e9682fc78530cb837938da
MRI_SHA=a009051127f64dc3dd554d5f5b589870ea72106d9642c21b4e7093e478cfc309

ok() { [ -f "$1" ] && [ "$(sha256sum "$1" | cut -d' ' -f1)" = "$2" ]; }

fetch_deb() {
  local pkg=$1
  if ! ls data/cache/"${pkg}"_*.deb >/dev/null 2>&1; then
    if ! (cd data/cache && apt-get download "$pkg" >/dev/null 2>&1); then
      # The package lists may be missing or stale: refresh them once and retry.
      sudo=""
      [ "$(id -u)" -eq 0 ] || sudo="sudo"
      $sudo apt-get update -qq >/dev/null 2>&1 || true
      (cd data/cache && apt-get download "$pkg" >/dev/null 2>&1) || {
        echo "fetch-data: apt-get download $pkg failed (is Debian's archive reachable?)" >&2
        exit 1
      }
    fi
  fi
  ls data/cache/"${pkg}"_*.deb | head -n1
}

if ok data/cranium.raw "$CT_SHA"; then
  echo "fetch-data: data/cranium.raw present"
else
  deb=$(fetch_deb invesalius-examples)
  dpkg-deb --fsys-tarfile "$deb" | tar -xO ./usr/share/doc/invesalius-examples/examples/Cranium.inv3 \
    | tar -xzO tmpocjcea/matrix.dat > data/cranium.raw
  ok data/cranium.raw "$CT_SHA" || { echo "fetch-data: data/cranium.raw has the wrong sha256" >&2; exit 1; }
  echo "fetch-data: wrote data/cranium.raw (head CT, 256x256x108 int16 HU, 0.957x0.957x1.5 mm)"
fi

if ok data/ch2.nii.gz "$MRI_SHA"; then
  echo "fetch-data: data/ch2.nii.gz present"
else
  deb=$(fetch_deb mricron-data)
  dpkg-deb --fsys-tarfile "$deb" | tar -xO ./usr/share/mricron/templates/ch2.nii.gz > data/ch2.nii.gz
  ok data/ch2.nii.gz "$MRI_SHA" || { echo "fetch-data: data/ch2.nii.gz has the wrong sha256" >&2; exit 1; }
  echo "fetch-data: wrote data/ch2.nii.gz (T1 MRI, 181x217x181 uint8 NIfTI-1, 1 mm)"
fi
