#!/usr/bin/env bash
# Installs what the project needs from Debian (bookworm) and builds it.
# Usage: bash scripts/setup.sh        (uses sudo for apt-get when not root)
# Works from any directory; safe to run again.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

case "${1:-}" in
  -h|--help|help)
    cat <<'EOF'
usage: bash scripts/setup.sh
       bash scripts/setup.sh --help

Installs the Debian (bookworm) packages the project needs with apt-get
(LIGGGHTS 3.8, Open MPI, cmake, g++, GoogleTest, numpy, matplotlib, scipy,
pytest; with sudo when not root), then builds build/liggghts-pfc and the
tests with cmake. Safe to run again: what is installed stays, the build is
brought up to date.

Example:
  bash scripts/setup.sh && scripts/run_case.sh runs/reference h=10

Expected time: a few minutes, mostly apt-get (README.md). It ends with
"== built <repo>/build/liggghts-pfc".
EOF
    exit 0 ;;
  "") ;;
  *) echo "setup.sh: unknown argument '$1' (it takes none; --help)" >&2; exit 2 ;;
esac

packages=(
  # LIGGGHTS 3.8 (executable, library, headers, manual) and Open MPI
  liggghts libliggghts-dev liggghts-doc openmpi-bin libopenmpi-dev
  # build and C++ tests
  cmake g++ make googletest libgtest-dev
  # post-processing and Python tests, for /usr/bin/python3 (python3-pil, which
  # matplotlib depends on, decodes the movie's frames in tests/scene)
  python3 python3-numpy python3-matplotlib python3-scipy python3-pytest python3-pil
  # coreutils' stdbuf keeps LIGGGHTS' messages when a rank aborts; flock for bed
  # caches; pgrep to stop a sweep's cases
  coreutils util-linux procps
  # Slurm and its authentication daemon: tests/cluster starts a one-node
  # cluster (no systemd needed) to run sweeps through scripts/cluster/submit.sh
  slurm-wlm munge
  # ParaView (pvbatch) renders the force-chain figures, offscreen in Xvfb when
  # there is no display (scripts/render_case.sh); liggghts only recommends it
  paraview xvfb
)

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "== installing Debian packages"
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q "${packages[@]}"

echo "== building $repo/build"
cmake -S "$repo" -B "$repo/build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$repo/build" -j "$(nproc)"
echo "== built $repo/build/liggghts-pfc"
