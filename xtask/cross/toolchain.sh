#!/usr/bin/env bash
# The cross toolchain of `cargo xtask dist --targets ...` on a Debian 12 machine without rustup
# targets: the C linkers and runners from apt, and Debian's rustc-web (a newer rustc than the
# rustup toolchain in use, with the std source) extracted into a folder, not installed (its
# packages conflict with rustup's). The rustup cargo drives that rustc with -Zbuild-std, so std
# is compiled for each target from the source shipped in rust-web-src.
#
#   toolchain.sh apt     TARGET...   apt packages for the targets (win64, aarch64-linux)
#   toolchain.sh rustc               extract rustc-web; prints the path of its rustc (a wrapper)
#
# The sysroot goes to $DLPM_TOOLCHAIN_DIR (default ~/.cache/dlpm-toolchain), one folder per
# rustc-web version, made in a temporary folder and renamed, so concurrent runs do not see
# half a sysroot.
#
# Exit status 3: this machine cannot install what is missing (not root, no apt, the archive
# unreachable); `cargo xtask test` then skips the cross-platform check outside CI.
set -euo pipefail

RUSTC_WEB_VERSION=1.96.0+dfsg1-1~deb12u2
LLVM_PKG=libllvm22
STD_PKG=libstd-rust-web-1.96

apt_install() {
    local missing=()
    for p in "$@"; do
        dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed' || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    echo "toolchain.sh: apt-get install ${missing[*]}" >&2
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
        echo "toolchain.sh: not root or no apt-get: install them by hand: apt-get install --no-install-recommends ${missing[*]}" >&2
        exit 3
    fi
    apt-get update -qq || { echo "toolchain.sh: apt-get update failed: the archive is unreachable" >&2; exit 3; }
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
}

# apt-get download of the rustc-web packages into the current folder (no root needed).
download() {
    local pkgs=("rustc-web=$RUSTC_WEB_VERSION" "$STD_PKG=$RUSTC_WEB_VERSION"
        "libstd-rust-web-dev=$RUSTC_WEB_VERSION" "rust-web-src=$RUSTC_WEB_VERSION")
    command -v apt-get >/dev/null || { echo "toolchain.sh: no apt-get" >&2; exit 3; }
    apt-get download -qq "${pkgs[@]}" >&2 && return 0
    # a stale package list: refresh it (as root) and try again
    if [ "$(id -u)" = 0 ] && apt-get update -qq && apt-get download -qq "${pkgs[@]}" >&2; then
        return 0
    fi
    echo "toolchain.sh: cannot download ${pkgs[*]} (bookworm-security)" >&2
    exit 3
}

case "${1:-}" in
apt)
    shift
    pkgs=()
    for t in "$@"; do
        case "$t" in
        win64) pkgs+=(gcc-mingw-w64-x86-64 wine64) ;;
        aarch64-linux) pkgs+=(gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user) ;;
        *) echo "toolchain.sh: unknown target $t" >&2; exit 2 ;;
        esac
    done
    # rustc-web links against this LLVM; it is an ordinary library, installing it is harmless.
    pkgs+=("$LLVM_PKG")
    apt_install "${pkgs[@]}"
    ;;
rustc)
    base="${DLPM_TOOLCHAIN_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/dlpm-toolchain}"
    dir="$base/rustc-web-${RUSTC_WEB_VERSION//[^A-Za-z0-9.+-]/_}"
    if [ ! -x "$dir/rustc" ]; then
        apt_install "$LLVM_PKG"
        mkdir -p "$base"
        tmp="$(mktemp -d "$base/.tmp.XXXXXX")"
        trap 'rm -rf "$tmp"' EXIT
        (
            cd "$tmp"
            download
            mkdir root
            for d in ./*.deb; do dpkg-deb -x "$d" root; done
            rm -f ./*.deb
            # -Zbuild-std looks for the std source at <sysroot>/lib/rustlib/src/rust.
            mkdir -p root/usr/lib/rustlib/src
            ln -sfn ../../../src/rustc-"${RUSTC_WEB_VERSION%%+*}" root/usr/lib/rustlib/src/rust
            [ -f root/usr/lib/rustlib/src/rust/library/Cargo.lock ] ||
                { echo "toolchain.sh: rust-web-src has no library/Cargo.lock under usr/src" >&2; ls root/usr/src >&2; exit 1; }
        )
        # rustc finds its sysroot from its own path, librustc_driver through this variable.
        cat >"$tmp/root/rustc" <<'WRAP'
#!/bin/sh
here="$(dirname "$0")"
LD_LIBRARY_PATH="$here/usr/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" exec "$here/usr/bin/rustc" "$@"
WRAP
        chmod +x "$tmp/root/rustc"
        "$tmp/root/rustc" -vV >&2
        rm -rf "$dir"
        mv "$tmp/root" "$dir"
    fi
    echo "$dir/rustc"
    ;;
*)
    sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
    ;;
esac
