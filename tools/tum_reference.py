#!/usr/bin/python3
"""Reference ATE values computed with the TUM RGB-D benchmark tools' conventions.

An independent re-implementation (numpy only, no mspipe code) of what
`evaluate_ate.py` (Sturm et al., TUM RGB-D benchmark) does, used once to obtain
the reference numbers hard-coded in plugins/eval/tests/test_trajectory_reference.cpp:

  * read_file_list: '#' lines skipped, ',' and tabs as separators, a dict by timestamp;
  * associate: candidate pairs (|a - b| < max_difference), sorted as tuples
    (diff, a, b), taken greedily with each timestamp used once, then sorted;
  * align (Horn): SVD of the cross-covariance of the zero-centred point sets,
    reflection fixed with S = diag(1, 1, -1), t = mean(data) - R mean(model);
  * sim3: the evaluate_ate_scale.py variant, s = sum(d_i . R m_i) / sum |m_i|^2
    over zero-centred sets, which equals Umeyama's trace(D S) / var(model);
  * rmse = sqrt(mean(|s R m + t - d|^2)), mean, median, max of the per-pose errors.

Usage:
  /usr/bin/python3 tools/tum_reference.py GROUNDTRUTH ESTIMATE [--alignment se3|sim3|none]
                                          [--max-difference 0.02]
  /usr/bin/python3 tools/tum_reference.py --data ../shared/data   # the reference cases
"""

import argparse
import os
import sys

import numpy


def read_file_list(filename):
    with open(filename) as f:
        data = f.read()
    lines = data.replace(",", " ").replace("\t", " ").split("\n")
    rows = [[v.strip() for v in line.split(" ") if v.strip() != ""]
            for line in lines if len(line) > 0 and line[0] != "#"]
    rows = [(float(r[0]), r[1:]) for r in rows if len(r) > 1]
    return dict(rows)


def associate(first_list, second_list, max_difference, offset=0.0):
    first_keys = sorted(first_list.keys())
    second_keys = sorted(second_list.keys())
    second = numpy.array(second_keys)
    # Same candidate set as TUM's O(N*M) comprehension, found with a sorted search.
    potential = []
    for a in first_keys:
        lo = numpy.searchsorted(second, a - offset - max_difference, side="left")
        hi = numpy.searchsorted(second, a - offset + max_difference, side="right")
        for b in second_keys[max(lo - 1, 0):hi + 1]:
            diff = abs(a - (b + offset))
            if diff < max_difference:
                potential.append((diff, a, b))
    potential.sort()
    used_first, used_second = set(), set()
    matches = []
    for _, a, b in potential:
        if a not in used_first and b not in used_second:
            used_first.add(a)
            used_second.add(b)
            matches.append((a, b))
    matches.sort()
    return matches


def align(model, data, alignment):
    """model, data: 3xN. Returns (rot, trans, scale, per-pose translation errors)."""
    if alignment == "none":
        rot, trans, scale = numpy.identity(3), numpy.zeros((3, 1)), 1.0
    else:
        model_mean = model.mean(1).reshape(3, 1)
        data_mean = data.mean(1).reshape(3, 1)
        model_zc = model - model_mean
        data_zc = data - data_mean
        w = numpy.zeros((3, 3))
        for column in range(model.shape[1]):
            w += numpy.outer(model_zc[:, column], data_zc[:, column])
        u, _, vh = numpy.linalg.svd(w.transpose())
        s = numpy.identity(3)
        if numpy.linalg.det(u) * numpy.linalg.det(vh) < 0:
            s[2, 2] = -1
        rot = u @ s @ vh
        scale = 1.0
        if alignment == "sim3":
            rotmodel = rot @ model_zc
            dots = float(numpy.sum(data_zc * rotmodel))
            norms = float(numpy.sum(model_zc * model_zc))
            scale = dots / norms
        trans = data_mean - scale * rot @ model_mean
    err = scale * rot @ model + trans - data
    return rot, trans, scale, numpy.sqrt(numpy.sum(err * err, 0))


def evaluate(groundtruth_file, estimate_file, alignment, max_difference):
    first_list = read_file_list(groundtruth_file)
    second_list = read_file_list(estimate_file)
    matches = associate(first_list, second_list, max_difference)
    if len(matches) < 2:
        sys.exit("too few matches between %s and %s" % (groundtruth_file, estimate_file))
    first_xyz = numpy.array([[float(v) for v in first_list[a][0:3]] for a, b in matches]).transpose()
    second_xyz = numpy.array([[float(v) for v in second_list[b][0:3]] for a, b in matches]).transpose()
    _, _, scale, e = align(second_xyz, first_xyz, alignment)
    return {
        "matched": len(matches),
        "rmse": numpy.sqrt(numpy.dot(e, e) / len(e)),
        "mean": numpy.mean(e),
        "median": numpy.median(e),
        "max": numpy.max(e),
        "scale": scale,
    }


def report(label, result):
    print("%s: matched %d  ate_rmse %.12f  ate_mean %.12f  ate_median %.12f  ate_max %.12f  scale %.12f" %
          (label, result["matched"], result["rmse"], result["mean"], result["median"], result["max"],
           result["scale"]))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("groundtruth", nargs="?")
    parser.add_argument("estimate", nargs="?")
    parser.add_argument("--alignment", default="se3", choices=["none", "se3", "sim3"])
    parser.add_argument("--max-difference", type=float, default=0.02)
    parser.add_argument("--data", help="the shared data folder: print the reference cases")
    args = parser.parse_args()
    if args.data:
        traj = os.path.join(args.data, "trajectories")
        cases = [("fr1_xyz rgbdslam se3", "freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", "se3"),
                 ("fr2_desk ORB_kf_mono sim3", "fr2_desk_groundtruth.txt", "fr2_desk_ORB_kf_mono.txt", "sim3"),
                 ("fr2_desk ORB se3", "fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt", "se3"),
                 ("fr1_xyz ORB_kf_mono sim3", "freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-ORB_kf_mono.txt", "sim3")]
        for label, gt, est, alignment in cases:
            report(label, evaluate(os.path.join(traj, gt), os.path.join(traj, est), alignment, args.max_difference))
        return
    if not args.groundtruth or not args.estimate:
        parser.error("give GROUNDTRUTH and ESTIMATE, or --data")
    report(args.alignment, evaluate(args.groundtruth, args.estimate, args.alignment, args.max_difference))


if __name__ == "__main__":
    main()
