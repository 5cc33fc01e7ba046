#!/usr/bin/env bash
# Installs the Debian (bookworm) packages RoboForge Bench builds with. Run as root.
# libopenblas0-pthread: libtorch's matrix products go through libblas.so.3, which is otherwise
# Debian's unoptimised reference BLAS (the motion VAE trained 6x slower on it). The code pins it
# to one BLAS thread (methods/training/torch/torch_threads.h), so torch's thread count alone
# decides the results; unlike the serial build it is safe to call from two threads at once,
# which the generator's sampler does.
set -euo pipefail
packages=(
  build-essential cmake ninja-build ccache clang libclang-rt-14-dev pkg-config
  libbullet-dev libbullet-extras-dev libeigen3-dev liburdfdom-dev libassimp-dev libtinyxml2-dev
  libmujoco-dev libmujoco-samples libqhull-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  libspdlog-dev libfmt-dev libzip-dev libtorch-dev
  libopenblas0-pthread
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
