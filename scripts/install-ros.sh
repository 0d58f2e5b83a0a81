#!/usr/bin/env bash
# ROS 1 for alongside.deploy: Debian's ros-core and Python message packages, and a .pth file
# that lets the project's venv import them (appended after the venv's own site-packages, so the
# venv's numpy and PyYAML stay first). Idempotent: apt-get runs only when a package is missing.
# Usage: scripts/install-ros.sh [VENV]   (default .venv)
set -euo pipefail
VENV=${1:-.venv}
DIST=/usr/lib/python3/dist-packages
PKGS=(ros-core python3-rospy python3-geometry-msgs python3-sensor-msgs python3-nav-msgs python3-rosbag
      python3-tf2-msgs python3-rosgraph-msgs)

missing=()
for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "install-ros.sh: no apt-get here; ROS 1 needs the Debian packages ${missing[*]}. Fix: install them" \
             "by hand (the ROS tests are skipped until roscore is on PATH)." >&2
        exit 0
    fi
    SUDO=()
    [ "$(id -u)" -eq 0 ] || SUDO=(sudo)
    echo "install-ros.sh: installing ${missing[*]}"
    "${SUDO[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${SUDO[@]}" apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if [ ! -x "$VENV/bin/python" ]; then
    echo "install-ros.sh: $VENV/bin/python not found. Fix: run 'make setup' first, or pass the venv folder." >&2
    exit 1
fi
venv_ver=$("$VENV/bin/python" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
deb_ver=$(/usr/bin/python3 -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null || echo none)
if [ "$venv_ver" != "$deb_ver" ]; then
    echo "install-ros.sh: the venv runs Python $venv_ver, Debian's rospy is built for $deb_ver. Fix: make the" \
         "venv with /usr/bin/python3 (make PY=/usr/bin/python3 setup)." >&2
    exit 1
fi
site=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
echo "$DIST" > "$site/zz-debian-ros.pth"
"$VENV/bin/python" -c 'import rospy, rosbag, sensor_msgs.msg, nav_msgs.msg, geometry_msgs.msg, tf2_msgs.msg' \
    || { echo "install-ros.sh: the venv still cannot import rospy. Fix: check $DIST holds rospy." >&2; exit 1; }
