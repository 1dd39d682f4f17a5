#!/usr/bin/env bash
# Installs the MuJoCo 3.17.0 shared library and headers for the `mujoco`
# feature of walkmimic (crate mujoco-rs 7.x) into third_party/mujoco/ of this
# repository (ignored by git):
#
#   third_party/mujoco/lib/libmujoco.so.3.17.0   (from the PyPI wheel)
#   third_party/mujoco/lib/libmujoco.so -> libmujoco.so.3.17.0
#   third_party/mujoco/include/mujoco/*.h
#
# The library comes from PyPI's `mujoco==3.17.0` wheel (the official build,
# self-contained: it needs only libc/libm/libdl/libpthread/librt). The wheel
# is pinned by file name and sha256, so the same bytes install everywhere
# whatever the local Python version. `.cargo/config.toml` points
# MUJOCO_DYNAMIC_LINK_DIR at third_party/mujoco/lib and the build scripts of
# host/, tests/ and benches/ add an rpath to it, so binaries run without
# LD_LIBRARY_PATH.
#
# Idempotent: does nothing when the library is already there. Needs python3
# with pip (no unzip). Usage: bash host/mujoco-setup.sh [--force]
set -euo pipefail

version=3.17.0
wheel="mujoco-${version}-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl"
wheel_sha256=d66928d86a2d1b601bbaa4dc11db50214d17d5301bb8afd84721313b67ff0874

root="$(cd "$(dirname "$0")/.." && pwd)"
dest="$root/third_party/mujoco"
lib="$dest/lib/libmujoco.so.${version}"

if [ "${1:-}" != "--force" ] && [ -f "$lib" ] && [ -L "$dest/lib/libmujoco.so" ] \
  && [ -f "$dest/include/mujoco/mujoco.h" ]; then
  echo "mujoco-setup: MuJoCo ${version} is already in ${dest}"
  exit 0
fi

case "$(uname -s)-$(uname -m)" in
  Linux-x86_64) ;;
  *)
    echo "mujoco-setup: only Linux x86_64 is supported (this is $(uname -s)-$(uname -m))" >&2
    exit 1
    ;;
esac

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

echo "mujoco-setup: downloading ${wheel} from PyPI"
python3 -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
  --python-version 3.11 --implementation cp --abi cp311 \
  --platform manylinux_2_28_x86_64 \
  -d "$tmp" "mujoco==${version}" 2>&1 | grep -v "Running pip as the 'root' user" || true
if [ ! -f "$tmp/$wheel" ]; then
  echo "mujoco-setup: pip did not deliver $wheel (got: $(ls "$tmp"))" >&2
  exit 1
fi

got="$(sha256sum "$tmp/$wheel" | cut -d' ' -f1)"
if [ "$got" != "$wheel_sha256" ]; then
  echo "mujoco-setup: sha256 of $wheel is $got, expected $wheel_sha256" >&2
  exit 1
fi

rm -rf "$dest"
mkdir -p "$dest/lib" "$dest/include"
python3 - "$tmp/$wheel" "$dest" "$version" <<'EOF'
import os, shutil, sys, zipfile
wheel, dest, version = sys.argv[1:]
with zipfile.ZipFile(wheel) as z:
    names = z.namelist()
    libname = f"mujoco/libmujoco.so.{version}"
    if libname not in names:
        sys.exit(f"mujoco-setup: {libname} is not in the wheel")
    with z.open(libname) as src, open(os.path.join(dest, "lib", f"libmujoco.so.{version}"), "wb") as dst:
        shutil.copyfileobj(src, dst)
    headers = [n for n in names if n.startswith("mujoco/include/mujoco/") and n.endswith(".h")]
    if not any(n.endswith("/mujoco.h") for n in headers):
        sys.exit("mujoco-setup: the wheel has no mujoco/include/mujoco/mujoco.h")
    os.makedirs(os.path.join(dest, "include", "mujoco"), exist_ok=True)
    for n in headers:
        with z.open(n) as src, open(os.path.join(dest, "include", "mujoco", os.path.basename(n)), "wb") as dst:
            shutil.copyfileobj(src, dst)
EOF
ln -sf "libmujoco.so.${version}" "$dest/lib/libmujoco.so"
echo "$wheel sha256 $wheel_sha256" > "$dest/SOURCE"
echo "mujoco-setup: installed MuJoCo ${version} into ${dest}"
