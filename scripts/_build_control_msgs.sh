#!/usr/bin/env bash
# Build the FollowJointTrajectory subset of control_msgs (scripts/control_msgs)
# into a venv prefix, following platform.md "control_msgs in a pip venv".
#
# Usage: scripts/_build_control_msgs.sh VENV
# Needs cmake, make and a C/C++ compiler; the ament/rosidl wheels must already
# be installed in VENV. The build folder is temporary and removed on success;
# on failure its log is kept and named.
set -euo pipefail

venv=$(cd "${1:?usage: $0 VENV}" && pwd)
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src="$here/control_msgs"
python="$venv/bin/python"
jobs=${ROBOT_3R_BUILD_JOBS:-2}

# Prefer a venv-local cmake (pip install cmake) over none at all.
export PATH="$venv/bin:$PATH"
"$python" "$here/_fix_cmake_exports.py" "$venv" >/dev/null

build=$(mktemp -d "${TMPDIR:-/tmp}/robot_3r_control_msgs.XXXXXX")
log="$build/build.log"
export AMENT_PREFIX_PATH="$venv"
export CMAKE_PREFIX_PATH="$venv"

if ! {
  cmake -S "$src" -B "$build" \
    -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$venv" \
    -DCMAKE_INSTALL_PREFIX="$venv" \
    -DPython3_EXECUTABLE="$python" \
    -DPYTHON_EXECUTABLE="$python" \
    -DBUILD_TESTING=OFF &&
  make -C "$build" -j"$jobs" install
} >"$log" 2>&1; then
  echo "control_msgs build failed; last lines of $log:" >&2
  tail -n 25 "$log" >&2
  exit 1
fi
rm -rf "$build"
