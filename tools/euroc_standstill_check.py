#!/usr/bin/python3
"""How still is a standing-still EuRoC recording, by its ground truth and by its images?

For the first and each later frame of cam0 (default: ../shared/data/euroc_v101_micro) prints
- the ground truth's camera motion since the first frame (T_WC = T_WB T_BS, the pose nearest
  in time): translation (mm) and rotation (millidegrees), in the first camera's frame;
- the images' motion: SIFT matches frame 0 -> frame k, undistorted, fitted by least squares
  with the small-motion flow of a rotation plus a radial scale (the forward motion over the
  depth); its median residual says how well that fits (px).
And the ATE (se3) of the estimate that never moves: the RMS of the ground-truth positions
about their mean. Independent of mspipe (numpy + OpenCV's Python bindings):
  apt-get install python3-numpy python3-opencv && /usr/bin/python3 tools/euroc_standstill_check.py
Issue 23: on euroc_v101_micro the ground truth turns 0.171 deg and moves 1.42 mm over the 40
frames; the images turn 0.009 deg (a fit to 0.04 px) and scale by 3.5e-5 (under 0.1 mm forward
at the map's median depth, 2.2 m): at this sequence's scale the ground truth's error is larger than the motion.
"""
import argparse
import os

import cv2
import numpy as np


def rotation_of_quaternion(x, y, z, w):
    q = np.array([w, x, y, z]) / np.linalg.norm([w, x, y, z])
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rotation_vector(R):
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return np.zeros(3)
    return angle / (2 * np.sin(angle)) * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def read_sensor(path):
    """T_BS, K and the radial-tangential coefficients of an EuRoC sensor.yaml."""
    text = open(path).read()

    def numbers_after(key):
        i = text.index("[", text.index(key))
        return [float(x) for x in text[i + 1:text.index("]", i)].replace("\n", " ").split(",")]

    T = np.array(numbers_after("T_BS")).reshape(4, 4)
    fu, fv, cu, cv = numbers_after("intrinsics:")
    return T, np.array([[fu, 0, cu], [0, fv, cv], [0, 0, 1]]), np.array(numbers_after("distortion_coefficients:"))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=os.path.join(here, "../../shared/data/euroc_v101_micro"))
    ap.add_argument("--every", type=int, default=4, help="print every N-th frame (and the last)")
    a = ap.parse_args()
    mav0 = os.path.join(a.data, "mav0")
    T_bs, K, D = read_sensor(os.path.join(mav0, "cam0/sensor.yaml"))
    rows = [l.strip().split(",") for l in open(os.path.join(mav0, "cam0/data.csv")) if not l.startswith("#")]
    stamps = np.array([int(r[0]) for r in rows]) * 1e-9
    images = [os.path.join(mav0, "cam0/data", r[1].strip()) for r in rows]
    gt = np.loadtxt(os.path.join(mav0, "state_groundtruth_estimate0/groundtruth_tum.txt"))
    poses = []
    for t in stamps:
        r = gt[np.argmin(np.abs(gt[:, 0] - t))]
        T = np.eye(4)
        T[:3, :3] = rotation_of_quaternion(*r[4:8])
        T[:3, 3] = r[1:4]
        poses.append(T @ T_bs)
    P = np.array([T[:3, 3] for T in poses])
    print(f"{len(stamps)} frames; ATE (se3) of the estimate that never moves: "
          f"{1000 * np.sqrt(((P - P.mean(0)) ** 2).sum(1).mean()):.3f} mm")

    sift = cv2.SIFT_create(4000)
    im0 = cv2.imread(images[0], cv2.IMREAD_GRAYSCALE)
    k0, d0 = sift.detectAndCompute(im0, None)
    print("frame | ground truth: translation (mm), |t|, rotation (mdeg), |r| | images: rotation (mdeg), |r|, "
          "radial scale - 1, median residual (px), matches")
    for k in range(1, len(stamps)):
        if k % a.every and k != len(stamps) - 1:
            continue
        rel = np.linalg.inv(poses[0]) @ poses[k]
        gt_t, gt_r = 1000 * rel[:3, 3], 1000 * np.degrees(rotation_vector(rel[:3, :3]))
        k1, d1 = sift.detectAndCompute(cv2.imread(images[k], cv2.IMREAD_GRAYSCALE), None)
        m = [p for p, q in cv2.BFMatcher().knnMatch(d0, d1, k=2) if p.distance < 0.7 * q.distance]
        p0 = np.float32([k0[p.queryIdx].pt for p in m]).reshape(-1, 1, 2)
        p1 = np.float32([k1[p.trainIdx].pt for p in m]).reshape(-1, 1, 2)
        u0 = cv2.undistortPoints(p0, K, D).reshape(-1, 2).astype(float)
        u1 = cv2.undistortPoints(p1, K, D).reshape(-1, 2).astype(float)
        u, v = u0[:, 0], u0[:, 1]
        n = len(u)
        # Small-motion flow of a camera rotation (wx, wy, wz) and a radial scale s in normalised coordinates.
        A = np.zeros((2 * n, 4))
        A[:n, 0], A[n:, 0] = u * v, 1 + v * v
        A[:n, 1], A[n:, 1] = -(1 + u * u), -u * v
        A[:n, 2], A[n:, 2] = v, -u
        A[:n, 3], A[n:, 3] = u, v
        b = np.r_[u1[:, 0] - u, u1[:, 1] - v]
        inliers = np.ones(2 * n, bool)
        for _ in range(4):
            x = np.linalg.lstsq(A[inliers], b[inliers], rcond=None)[0]
            residual = np.abs(A @ x - b) * K[0, 0]
            inliers = residual < 0.5
        im_r = 1000 * np.degrees(x[:3])
        print(f"{k:5d} | {np.round(gt_t, 2)}, {np.linalg.norm(gt_t):.2f} mm, {np.round(gt_r, 0)}, "
              f"{np.linalg.norm(gt_r):.0f} mdeg | {np.round(im_r, 1)}, {np.linalg.norm(im_r):.1f} mdeg, "
              f"{x[3]:.1e}, {np.median(residual[inliers]):.3f}, {n}")


if __name__ == "__main__":
    main()
