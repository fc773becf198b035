#!/usr/bin/env bash
# deploy/setup.sh -- install the Debian 12 packages dustdem needs, if missing.
#
#   bash deploy/setup.sh            # as root (or with sudo available)
#
# Build:   gcc, make, cmake, pkg-config
# Core:    OpenMP (ships with gcc)
# proto:   libcjson-dev
# daemon:  libhdf5-dev + hdf5-tools (checkpoints), libzmq3-dev (server/client)
# tests:   python3 (integration checks), clang + libclang-rt-14-dev (fuzzing, sanitizers),
#          munge slurmctld slurmd slurm-client (the one-node Slurm of tests/slurm;
#          their post-install scripts may fail to start services where no init
#          system runs: harmless, deploy/slurm/local-cluster.sh starts its own)
# docs:    gnuplot-nox (plots of the accuracy tables)
set -euo pipefail

packages=(build-essential cmake pkg-config libcjson-dev libhdf5-dev hdf5-tools libzmq3-dev
          python3 gnuplot-nox clang libclang-rt-14-dev munge slurmctld slurmd slurm-client)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
