#!/usr/bin/env bash
# The main job: launch the emulated robot's node graph on the default mission
# (cruise, turn, dive, surface), free-running on sim time, record every topic into
# bags/rosbag2_<date>-<time>/ (rosbag2 MCAP), and print the mission's summary. The
# robot's three nodes run as one process (--one-process), the recorder and the mission
# as their own.
# Bounded: the mission takes 90 s of sim time; the launcher stops at 300 s wall.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$PWD/src/shark_sim/config/cyclonedds_loopback.xml}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
timeout 360 .venv/bin/shark-launch --mission --free-run --one-process --record --timeout 300 "$@"
