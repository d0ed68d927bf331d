#!/usr/bin/env bash
# Native anchors beside exo, in one run (issue 16; docs/performance.md "Speed round 3"):
# pinocchio 4.1 C++ (ABA, RNEA, CRBA; its templates compiled here with -O3 -march=native) and
# MuJoCo 4.0.1 C (RK4 mj_step; the wheel's prebuilt library) on exo's default arm, then exo's
# criterion medians for the same operations,
# then the native program again, and exo's ctrl.step from Python: one table, one invocation.
#
#   bash benches/native/run.sh [--quick]
#
# Needs: the worktree's venv (.venv) with exo built into it (maturin develop --release), the
# pip packages `pin` and `mujoco` in it (their C/C++ headers and libraries are used), Eigen's
# headers (Debian: apt-get install libeigen3-dev) and g++. Not part of CI: a timing run.
# The first build compiles pinocchio's templates and takes about 3 minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
# shellcheck disable=SC1091
source .venv/bin/activate
read -r PIN MJ < <(python -c "
import pathlib, pinocchio, mujoco
print(pathlib.Path(pinocchio.__file__).resolve().parents[4], pathlib.Path(mujoco.__file__).resolve().parent)")
EIGEN=${EIGEN_INCLUDE:-/usr/include/eigen3}
[ -f "$EIGEN/Eigen/Core" ] || { echo "Eigen headers: expected $EIGEN/Eigen/Core (apt-get install libeigen3-dev, or set EIGEN_INCLUDE)" >&2; exit 2; }
MJLIB=$(ls "$MJ"/libmujoco.so.* | head -n 1)
OUT=target/native
mkdir -p "$OUT"
if [ ! -x "$OUT/anchors" ] || [ benches/native/anchors.cpp -nt "$OUT/anchors" ]; then
  echo "building $OUT/anchors (g++ -O3 -march=native) ..." >&2
  # The BOOST_* definitions are those pinocchio's CMake config exports to its users.
  nice -n 10 g++ -std=c++17 -O3 -march=native -DNDEBUG \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -I"$EIGEN" -I"$PIN/include" -I"$MJ/include" benches/native/anchors.cpp -o "$OUT/anchors" \
    -L"$PIN/lib" -lboost_serialization "$MJLIB" -Wl,-rpath,"$PIN/lib" -Wl,-rpath,"$MJ"
fi
exec nice -n 10 python benches/native/run.py --native "$OUT/anchors" "$@"
