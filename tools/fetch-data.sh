#!/usr/bin/env bash
# Fetch the real volumes voltex renders (never committed; see ../shared/REFERENCE.md):
# - data/cranium.raw: head CT, 256 x 256 x 108 int16 Hounsfield units, little-endian,
#   spacing 0.957 x 0.957 x 1.5 mm, from Debian's invesalius-examples (GPL-2);
# - data/ch2.nii.gz: T1 MRI with scalp and skull, 181 x 217 x 181 uint8 NIfTI-1, 1 mm, from
#   Debian's mricron-data (BSD-3, MNI data).
# Idempotent: a file whose sha256 matches is kept (nothing is downloaded). Otherwise the
# package is fetched with apt-get download (no root needed for the download itself) into
# data/cache, the file extracted with dpkg-deb into a temporary name, checked, and only then
# moved into place, so an interrupted or corrupt run never leaves a wrong file under the
# final name. A cached package that yields the wrong file is deleted and downloaded again,
# once. `make data` and `make test` run this.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p data/cache

CT_SHA=d87fd5e6aaf2c4fdf4f3fe28ee3335192fc2464ed8e9682fc78530cb837938da
MRI_SHA=a009051127f64dc3dd554d5f5b589870ea72106d9642c21b4e7093e478cfc309

ok() { [ -f "$1" ] && [ "$(sha256sum "$1" | cut -d' ' -f1)" = "$2" ]; }

download() {
  local pkg=$1
  if ! (cd data/cache && apt-get download "$pkg" >/dev/null 2>&1); then
    # The package lists may be missing or stale: refresh them once and retry.
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -qq >/dev/null 2>&1 || true
    (cd data/cache && apt-get download "$pkg" >/dev/null 2>&1) || {
      echo "fetch-data: apt-get download $pkg failed (is Debian's archive reachable?)" >&2
      return 1
    }
  fi
}

# The cached package, if any (nothing, not a failure, when there is none).
cached_deb() {
  local f
  for f in data/cache/"$1"_*.deb; do
    [ -f "$f" ] && { echo "$f"; return 0; }
  done
  return 0
}

# extract_ct DEB OUT / extract_mri DEB OUT: the volume inside the package, written to OUT.
extract_ct() {
  dpkg-deb --fsys-tarfile "$1" | tar -xO ./usr/share/doc/invesalius-examples/examples/Cranium.inv3 \
    | tar -xzO tmpocjcea/matrix.dat >"$2"
}
extract_mri() {
  dpkg-deb --fsys-tarfile "$1" | tar -xO ./usr/share/mricron/templates/ch2.nii.gz >"$2"
}

# fetch FILE SHA PACKAGE EXTRACTOR DESCRIPTION
fetch() {
  local file=$1 sha=$2 pkg=$3 extract=$4 what=$5
  if ok "$file" "$sha"; then
    echo "fetch-data: $file present (sha256 checked)"
    return 0
  fi
  local tmp="$file.part"
  for attempt in 1 2; do
    local deb
    deb=$(cached_deb "$pkg")
    if [ -z "$deb" ]; then
      download "$pkg" || exit 1
      deb=$(cached_deb "$pkg")
    fi
    rm -f "$tmp"
    if [ -n "$deb" ] && "$extract" "$deb" "$tmp" 2>/dev/null && ok "$tmp" "$sha"; then
      mv -f "$tmp" "$file"
      echo "fetch-data: wrote $file ($what)"
      return 0
    fi
    rm -f "$tmp"
    if [ "$attempt" = 1 ]; then
      echo "fetch-data: ${deb:-$pkg} did not yield $file with the expected sha256; downloading it again" >&2
      rm -f data/cache/"$pkg"_*.deb
    fi
  done
  echo "fetch-data: $file: $pkg does not contain the expected file (sha256 $sha)" >&2
  exit 1
}

fetch data/cranium.raw "$CT_SHA" invesalius-examples extract_ct "head CT, 256x256x108 int16 HU, 0.957x0.957x1.5 mm"
fetch data/ch2.nii.gz "$MRI_SHA" mricron-data extract_mri "T1 MRI, 181x217x181 uint8 NIfTI-1, 1 mm"
