#!/usr/bin/env python3
"""Compares a run's fitted breathing model (breathing_model.yaml, slam.orb's artifact) with the synthetic
scene's own breathing: amplitude a * w(x, y) along +z at rate R, where w is the generator's breathing weight
(plugins/sensors/synthetic/scene.cpp, Scene::breathing_weight: 1 in the abdomen, fading to 0 at the walls).
Prints the fitted rate and its error, and the median relative amplitude error over the breathing points whose
true amplitude is at least 1 mm (a weak motion's relative error says little).
  scripts/breathing_model_error.py RUN_DIR RATE_PER_MINUTE AMPLITUDE_M
"""
import math
import re
import statistics
import sys


def smoothstep(e0, e1, x):
    t = min(max((x - e0) / (e1 - e0), 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


def weight(x, y):  # Scene::breathing_weight
    q = math.hypot(x / 0.085, y / 0.07)
    return (1.0 - smoothstep(0.45, 0.85, q)) * (0.6 + 0.4 * smoothstep(-0.05, 0.03, y))


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    run, rate, amplitude = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    path = f"{run}/breathing_model.yaml"
    try:
        text = open(path).read()
    except OSError as e:
        sys.exit(f"{path}: {e.strerror}")
    m = re.search(r"^rate_per_minute: (\S+)", text, re.M)
    if not m:
        sys.exit(f"{path}: no rate_per_minute (no valid model?)")
    fitted = float(m.group(1))
    errors = []
    for line in text.splitlines():
        if "breathing: true" not in line:
            continue
        c = re.search(r"centre: \[([^\]]+)\]", line)
        a = re.search(r"amplitude: ([^,}]+)", line)
        if not c or not a:
            sys.exit(f"{path}: cannot read the point line: {line.strip()}")
        x, y, _ = (float(v) for v in c.group(1).split(","))
        truth = amplitude * weight(x, y)
        if truth >= 0.001:
            errors.append(abs(float(a.group(1)) - truth) / truth)
    median = statistics.median(errors) if errors else float("nan")
    print(f"rate {fitted:.2f} /min ({100 * abs(fitted - rate) / rate:.1f} % off), median amplitude error "
          f"{100 * median:.1f} % over {len(errors)} points")


if __name__ == "__main__":
    main()
