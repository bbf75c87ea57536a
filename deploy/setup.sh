#!/usr/bin/env bash
# qdstar set-up on a fresh Debian 12 (as root, or as a user with sudo). Idempotent.
#
#   deploy/setup.sh deps    install the Debian packages (skipped when all are present)
#   deploy/setup.sh build   configure and build Release into build/ (Ninja)
#   deploy/setup.sh demo    deps + build + build/server/qdstard demo (Sod tube and 3D Sedov vs exact)
#   deploy/setup.sh test    deps + build + the whole test suite, then the unit tests again under
#                           AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/)
#
# Environment: QDSTAR_JOBS (parallel build jobs, default: the number of CPUs).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
JOBS="${QDSTAR_JOBS:-$(nproc)}"

APT_PACKAGES=(
  build-essential cmake ninja-build pkg-config libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev
  protobuf-compiler grpc-proto libhdf5-dev hdf5-tools libsqlite3-dev sqlite3 libeigen3-dev libcli11-dev
  libspdlog-dev libfmt-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
  python3-h5py python3-numpy python3-matplotlib
)

log() { printf '==> %s\n' "$*" >&2; }
die() { printf 'setup.sh: %s\n' "$*" >&2; exit 1; }

as_root() {
  if [[ "$(id -u)" -eq 0 ]]; then
    "$@"
  elif command -v sudo >/dev/null 2>&1; then
    sudo "$@"
  else
    die "need root (or sudo) to run: $*"
  fi
}

missing_packages() {
  local p
  for p in "${APT_PACKAGES[@]}"; do
    if [[ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)" != "install ok installed" ]]; then
      printf '%s\n' "$p"
    fi
  done
}

cmd_deps() {
  local missing
  mapfile -t missing < <(missing_packages)
  if [[ ${#missing[@]} -eq 0 ]]; then
    log "deps: all ${#APT_PACKAGES[@]} packages already installed"
    return 0
  fi
  log "deps: installing ${missing[*]}"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get update -q
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
}

# configure DIR [cmake args...]: (re)configure with Ninja; a cache from another generator is dropped.
configure() {
  local dir="$1"
  shift
  if [[ -f "$dir/CMakeCache.txt" ]] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$dir/CMakeCache.txt"; then
    log "$dir was configured with another generator: reconfiguring from scratch"
    rm -rf "$dir/CMakeCache.txt" "$dir/CMakeFiles"
  fi
  cmake -S "$ROOT" -B "$dir" -G Ninja "$@"
}

cmd_build() {
  log "build: Release into build/"
  configure build -DCMAKE_BUILD_TYPE=Release
  cmake --build build -j "$JOBS"
}

cmd_demo() {
  cmd_deps
  cmd_build
  log "demo: build/server/qdstard demo (outputs under out/demo)"
  build/server/qdstard demo --out out/demo
}

cmd_test() {
  # Tests run two at a time, each with OpenMP threads: idle threads must sleep, not spin.
  export OMP_WAIT_POLICY=PASSIVE
  cmd_deps
  cmd_build
  log "test: full suite (build/)"
  ctest --test-dir build --output-on-failure -j2

  log "test: unit tests under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/)"
  configure build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQDSTAR_SANITIZE=ON -DQDSTAR_BUILD_BENCH=OFF
  cmake --build build-asan -j "$JOBS"
  ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1" \
  UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1" \
    ctest --test-dir build-asan -L unit --output-on-failure -j2
  log "test: all passed"
}

case "${1:-}" in
  deps) cmd_deps ;;
  build) cmd_build ;;
  demo) cmd_demo ;;
  test) cmd_test ;;
  *)
    echo "usage: $0 deps|build|demo|test" >&2
    exit 2
    ;;
esac
