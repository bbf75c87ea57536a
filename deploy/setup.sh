#!/usr/bin/env bash
# qdstar set-up on a fresh Debian 12 (as root, or as a user with sudo). Idempotent.
#
#   deploy/setup.sh deps    install the Debian packages (skipped when all are present)
#   deploy/setup.sh build   configure and build Release into build/ (Ninja)
#   deploy/setup.sh demo    deps + build + the main job: qdstard serve on out/data, a small Q_D* sweep
#                           submitted and watched, the curve printed and plotted (out/qdstar_curve.svg),
#                           then the engine's own checks (qdstard demo: Sod tube, 3D Sedov vs exact)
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
  python3-h5py python3-numpy python3-matplotlib openssl libcivetweb-dev
  slurm-wlm munge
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

# The main job: qdstard on an embedded default (SQLite file and HDF5 folder under out/data), a small
# Q_D* sweep (basalt, 3 km/s, 45 deg, four target radii at 1,000 particles) submitted with its
# progress streamed, then the stored curve printed and plotted (out/qdstar_curve.svg). The sweep has
# an idempotency key: a second run finds the stored sweep instead of running it again.
cmd_demo() {
  cmd_deps
  cmd_build
  local data="${QDSTAR_DATA:-out/data}" addr="127.0.0.1:${QDSTAR_PORT:-50051}" pid
  mkdir -p "$data" out
  log "demo: qdstard serve --data $data --listen $addr (log: out/qdstard.log)"
  build/server/qdstard serve --data "$data" --listen "$addr" --workers 1 >out/qdstard.log 2>&1 &
  pid=$!
  trap 'kill -TERM '"$pid"' 2>/dev/null; wait '"$pid"' 2>/dev/null || true' EXIT
  export QDSTAR_SERVER="$addr"
  local i
  for i in $(seq 100); do
    build/client/qdstar list --limit 1 >/dev/null 2>&1 && break
    kill -0 "$pid" 2>/dev/null || die "qdstard did not start: $(tail -3 out/qdstard.log)"
    sleep 0.2
  done
  log "demo: a Q_D* sweep (4 searches); progress below"
  build/client/qdstar sweep --name demo-basalt-3kms --radii 3km,10km,30km,100km --materials basalt \
    --speeds 3000 --angles 45 --particles 1000 --key demo-basalt-3kms-v1 --watch
  log "demo: the stored Q_D* curve (plot: out/qdstar_curve.svg)"
  build/client/qdstar curve --material basalt --speed 3000 --angle 45 --particles 1000 --plot out/qdstar_curve.svg
  log "demo: the engine's own checks: build/server/qdstard demo (Sod tube and 3D Sedov against exact solutions)"
  build/server/qdstard demo --out-dir out/demo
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
