"""Loads goniocal's exports with the real readers (mrcal, cv2) and checks that they project like
RESULT.json's model to within the conversion error the export states, and that the .cameramodel
carries the region the observations covered (mrcal's valid_intrinsics_region) and, with
--extrapolated, the warning that the data covered too little of the image (without it: no warning).
usage: check_exports.py RESULT.json camera.yaml camera.cameramodel [--extrapolated]"""
import json
import sys

import cv2
import mrcal
import numpy as np


def goniocal_project(intr, xn, yn):
    """The issue-4 model, written again from the issue text (not from the C++)."""
    r2 = xn * xn + yn * yn
    radial = intr["k1"] * r2 + intr["k2"] * r2**2 + intr["k3"] * r2**3
    dx = xn * radial + intr["p1"] * (r2 + 2 * xn * xn) + 2 * intr["p2"] * xn * yn + intr["b1"] * xn + intr["b2"] * yn
    dy = yn * radial + 2 * intr["p1"] * xn * yn + intr["p2"] * (r2 + 2 * yn * yn)
    return np.stack([intr["u0"] + intr["ax"] * (xn + dx), intr["v0"] + intr["ay"] * (yn + dy)], axis=-1)


def main():
    result = json.load(open(sys.argv[1]))
    intr = {k: (v if v is not None else 0.0) for k, v in result["intrinsics"].items()}
    # Rays over the calibrated field (the observations' extent, as the export fit uses).
    us = np.array([o["u"] for o in result["residuals"]])
    vs = np.array([o["v"] for o in result["residuals"]])
    x = np.linspace((us.min() - intr["u0"]) / intr["ax"], (us.max() - intr["u0"]) / intr["ax"], 15) * 0.9
    y = np.linspace((vs.min() - intr["v0"]) / intr["ay"], (vs.max() - intr["v0"]) / intr["ay"], 15) * 0.9
    xn, yn = [a.ravel() for a in np.meshgrid(x, y)]
    truth = goniocal_project(intr, xn, yn)

    fs = cv2.FileStorage(sys.argv[2], cv2.FILE_STORAGE_READ)
    K = fs.getNode("camera_matrix").mat()
    dist = fs.getNode("distortion_coefficients").mat()
    stated_max = fs.getNode("conversion_max_error_px").real()
    assert K.shape == (3, 3) and dist.size == 5, (K, dist)
    points = np.stack([xn, yn, np.ones_like(xn)], axis=-1).reshape(-1, 1, 3)
    opencv, _ = cv2.projectPoints(points, np.zeros(3), np.zeros(3), K, dist)
    opencv = opencv.reshape(-1, 2)

    model = mrcal.cameramodel(sys.argv[3])
    lensmodel, q = model.intrinsics()
    assert lensmodel == "LENSMODEL_OPENCV8", lensmodel
    assert list(model.imagersize()) == [result["camera"]["width"], result["camera"]["height"]]
    via_mrcal = mrcal.project(np.stack([xn, yn, np.ones_like(xn)], axis=-1), lensmodel, q)

    # The region of validity: mrcal reads it as a closed contour, every accepted observation lies
    # in it, and its corners are observations (the convex hull, nothing invented).
    region = model.valid_intrinsics_region()
    assert region is not None and region.shape[1] == 2 and len(region) >= 4, region
    assert np.abs(region[0] - region[-1]).max() < 1e-9, "the region is not closed"
    accepted = np.array([[o["u"], o["v"]] for o in result["residuals"] if not o["rejected"]], dtype=np.float32)
    contour = region.astype(np.float32).reshape(-1, 1, 2)
    outside = [p for p in accepted if cv2.pointPolygonTest(contour, (float(p[0]), float(p[1])), True) < -1e-2]
    assert not outside, f"{len(outside)} observations outside valid_intrinsics_region, e.g. {outside[0]}"
    for corner in region:
        assert np.abs(accepted - corner).sum(axis=1).min() < 1e-3, f"region corner {corner} is no observation"
    yaml_region = fs.getNode("valid_intrinsics_region").mat()
    assert yaml_region is not None and np.abs(yaml_region - region).max() < 1e-6, "camera.yaml's region differs"
    area = cv2.contourArea(contour) / (result["camera"]["width"] * result["camera"]["height"])
    text = open(sys.argv[3]).read()
    warned = "# WARNING: the observations cover" in text
    extrapolated = "--extrapolated" in sys.argv[4:]
    assert warned == extrapolated, f"warning {warned}, wanted {extrapolated} (the region covers {area:.0%} of the image)"
    assert warned == (area < 0.5), f"warning {warned} for a region of {area:.0%} of the image"
    print(f"valid_intrinsics_region: {len(region)} corners, {area:.0%} of the image, warning {warned}")

    e_cv = np.abs(opencv - truth).max()
    e_mrcal = np.abs(via_mrcal - truth).max()
    agree = np.abs(opencv - via_mrcal).max()
    print(f"max |opencv - goniocal| {e_cv:.3g} px, |mrcal - goniocal| {e_mrcal:.3g} px, "
          f"|opencv - mrcal| {agree:.3g} px, stated max {stated_max:.3g} px")
    assert agree < 1e-6, "the two exports disagree"
    assert e_cv <= 1.5 * stated_max + 1e-3, "the OpenCV export is worse than it states"
    assert e_mrcal <= 1.5 * stated_max + 1e-3, "the mrcal export is worse than it states"


if __name__ == "__main__":
    main()
