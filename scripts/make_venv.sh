#!/usr/bin/env bash
# Create .venv from the pinned requirements and install dd2lm into it, editable.
set -euo pipefail
venv=${1:-.venv}
python=${PYTHON:-python3}
quiet() { grep -v "is ignored: it is neither a file nor a directory" || true; }
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check -r requirements/lock.txt 2>&1 | quiet
"$venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e . 2>&1 | quiet
# setup.cfg puts console scripts in lib/dd2lm (where `ros2 run` looks); link them into bin.
for script in "$venv"/lib/dd2lm/*; do ln -sf "../lib/dd2lm/$(basename "$script")" "$venv/bin/"; done
(cd / && "$OLDPWD/$venv/bin/python" -c "import rclpy, pinocchio, rosbags, sympy, scipy, dd2lm_sim, dd2lm_control, dd2lm_hw")
touch "$venv/.installed"
