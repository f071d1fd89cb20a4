# Shared by scripts/demo, scripts/test and scripts/bench: make sure the Debian packages kf needs are
# present, installing only what is missing, and fail early with a clear message otherwise.
# shellcheck shell=bash

kf_die() {
  echo "error: $*" >&2
  exit 1
}

# Packages every kf build needs; later capabilities add theirs here, so both commands stay whole.
# libclang-rt-dev: clang's runtime libraries, libFuzzer among them (scripts/fuzz); clang itself
# only recommends it. doxygen: the API reference and its test (docs/api.md).
KF_PACKAGES=(cmake ninja-build g++ clang pkg-config libeigen3-dev doctest-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libboost-dev libxsimd-dev python3-matplotlib clang-format libclang-rt-dev
  doxygen)

kf_ensure_packages() {
  [ "$(uname -s)" = Linux ] || kf_die "kf's scripts support Debian 12 (bookworm); this is $(uname -s)."
  command -v dpkg-query >/dev/null 2>&1 ||
    kf_die "no dpkg-query: kf's scripts support Debian 12 (bookworm); install the packages by hand: ${KF_PACKAGES[*]}"
  if [ -r /etc/os-release ]; then
    # shellcheck disable=SC1091
    . /etc/os-release
    case "${ID:-}:${ID_LIKE:-}" in
      debian:* | *:*debian*) ;;
      *) kf_die "unsupported OS '${PRETTY_NAME:-unknown}': kf's scripts support Debian 12 (bookworm)." ;;
    esac
  fi
  local missing=()
  local p
  for p in "${KF_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "kf: installing missing Debian packages: ${missing[*]}" >&2
  command -v apt-get >/dev/null 2>&1 || kf_die "missing packages (${missing[*]}) and no apt-get to install them."
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null 2>&1 || kf_die "missing packages (${missing[*]}): run as root or install sudo."
    sudo=(sudo)
  fi
  "${sudo[@]}" apt-get update -qq || kf_die "apt-get update failed."
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" ||
    kf_die "apt-get install ${missing[*]} failed."
}

kf_jobs() { nproc 2>/dev/null || echo 2; }
