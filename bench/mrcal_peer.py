# mrcal's calibration of a multi-camera rig from corners detected elsewhere: the peer that
# bench/mrcal_peer.cc runs with Debian's /usr/bin/python3 (which has python3-mrcal).
#
#   python3 mrcal_peer.py IN.json OUT_DIR
#
# IN.json (written by bench/mrcal_peer.cc):
#   {"lensmodel": "LENSMODEL_OPENCV4",
#    "grid": {"width_n": W, "height_n": H, "spacing": metres},
#    "cameras": [{"name": ..., "width": ..., "height": ..., "focal": pixels}, ...],
#    "observations": [{"frame": f, "camera": c, "points": [[ix, iy, u, v, weight], ...]}, ...]}
# observations sorted by (frame, camera), as mrcal requires; frames count from 0 with no gaps. Grid
# points not listed in an observation were not seen.
#
# Writes OUT_DIR/camera-<c>.cameramodel (mrcal's own result files) and OUT_DIR/result.json:
#   {"cameras": [{"intrinsics": [fx, fy, cx, cy, k1, k2, p1, p2], "R_ref_cam": 3x3 row-major,
#                 "t_ref_cam": [x, y, z], "rms_px": ..., "inliers": N}, ...],
#    "rms_px": ..., "outliers": N, "calobject_warp": [x, y]}
# the cameras' figures read back from the .cameramodel files; "outliers" counts the corners mrcal's
# outlier rejection dropped (not the unseen grid points). Exit status 3 when mrcal cannot be
# imported; 1 when the solve fails, with mrcal's message in OUT_DIR/error.txt.
#
# The recipe is mrcal-calibrate-cameras's (mrcal 2.2) without the image handling: a seed from the
# focal estimates (mrcal.seed_stereographic: board poses by PnP, camera poses from shared views),
# then one solve of everything (intrinsics core and distortion, extrinsics, board poses, the board's
# warp) with mrcal's outlier rejection and regularisation. Its two stereographic pre-solves are left
# out: from focal seeds 5-10 % off they moved the intrinsics by < 1e-6 px and tripled the time (every
# solve carries the grid's unseen points, bench/mrcal_peer.h).

import json
import sys

try:
    import numpy as np
    import mrcal
except ImportError as e:
    sys.stderr.write(f"mrcal not importable: {e}\n")
    sys.exit(3)


def main(in_path, out_dir):
    with open(in_path) as f:
        spec = json.load(f)
    lensmodel = spec["lensmodel"]
    W = spec["grid"]["width_n"]
    H = spec["grid"]["height_n"]
    spacing = spec["grid"]["spacing"]
    cameras = spec["cameras"]
    Ncameras = len(cameras)
    obs_in = spec["observations"]

    # Unseen grid points: mrcal's "missing" (-1, -1, weight -1), as its corners cache gives them.
    observations = np.full((len(obs_in), H, W, 3), -1.0)
    indices_frame_camera = np.zeros((len(obs_in), 2), dtype=np.int32)
    for i, o in enumerate(obs_in):
        indices_frame_camera[i] = (o["frame"], o["camera"])
        p = np.array(o["points"], dtype=float).reshape(-1, 5)
        ix = p[:, 0].astype(int)
        iy = p[:, 1].astype(int)
        observations[i, iy, ix, :] = p[:, 2:5]
    imagersizes = np.array([(c["width"], c["height"]) for c in cameras], dtype=np.int32)

    # mrcal 2.2's seeding (estimate_monocular_calobject_poses_Rt_tocam) drops only NaN points, not
    # those of weight < 0; here most grid points are unseen, so its copy marks them NaN.
    seed_observations = observations.copy()
    seed_observations[observations[..., 2] < 0] = np.nan
    intrinsics, extrinsics_rt_fromref, frames_rt_toref = mrcal.seed_stereographic(
        imagersizes=imagersizes,
        focal_estimate=[c["focal"] for c in cameras],
        indices_frame_camera=indices_frame_camera,
        observations=seed_observations,
        object_spacing=spacing)

    indices = np.hstack((indices_frame_camera, indices_frame_camera[:, (1,)] - 1)).astype(np.int32)
    Ndistortion = mrcal.lensmodel_num_params(lensmodel) - 4
    inputs = dict(intrinsics=np.hstack((intrinsics, np.zeros((Ncameras, Ndistortion)))),
                  extrinsics_rt_fromref=extrinsics_rt_fromref, frames_rt_toref=frames_rt_toref,
                  points=None, observations_board=observations,
                  indices_frame_camintrinsics_camextrinsics=indices,
                  observations_point=None, indices_point_camintrinsics_camextrinsics=None,
                  lensmodel=lensmodel, imagersizes=imagersizes, calibration_object_spacing=spacing,
                  calobject_warp=np.zeros(2),
                  do_optimize_intrinsics_core=True, do_optimize_intrinsics_distortions=True,
                  do_optimize_extrinsics=True, do_optimize_frames=True,
                  do_optimize_calobject_warp=True, do_apply_outlier_rejection=True,
                  do_apply_regularization=True)
    seen = observations[..., 2] > 0
    stats = mrcal.optimize(**inputs)

    # Residuals are weight * (projected - observed); the RMS is reported in plain pixels, over the
    # points mrcal kept (weight > 0 after its outlier rejection).
    x = stats["x"][:len(obs_in) * H * W * 2].reshape(len(obs_in), H, W, 2)
    weight = observations[..., 2]
    inlier = weight > 0
    err2 = np.zeros(weight.shape)
    err2[inlier] = np.sum(x[inlier] ** 2, axis=-1) / weight[inlier] ** 2
    cam_of_obs = indices_frame_camera[:, 1]

    result = {"cameras": [], "outliers": int(np.sum(seen & ~inlier)),
              "rms_px": float(np.sqrt(err2[inlier].mean())),
              "calobject_warp": inputs["calobject_warp"].tolist()}
    for c in range(Ncameras):
        path = f"{out_dir}/camera-{c}.cameramodel"
        mrcal.cameramodel(optimization_inputs=inputs, icam_intrinsics=c).write(path)
        model = mrcal.cameramodel(path)
        Rt = model.extrinsics_Rt_toref()  # rows 0-2: R, row 3: t; p_ref = R p_cam + t
        mine = inlier[cam_of_obs == c]
        n = int(mine.sum())
        result["cameras"].append({
            "intrinsics": model.intrinsics()[1].tolist(),
            "R_ref_cam": Rt[:3, :].ravel().tolist(),
            "t_ref_cam": Rt[3, :].tolist(),
            "rms_px": float(np.sqrt(err2[cam_of_obs == c][mine].mean())) if n else 0.0,
            "inliers": n})
    with open(f"{out_dir}/result.json", "w") as f:
        json.dump(result, f)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.stderr.write("usage: mrcal_peer.py IN.json OUT_DIR\n")
        sys.exit(2)
    try:
        main(sys.argv[1], sys.argv[2])
    except Exception as e:
        # The traceback goes to the log; the message alone to error.txt, for the caller's report.
        import traceback
        traceback.print_exc()
        with open(f"{sys.argv[2]}/error.txt", "w") as f:
            f.write(str(e))
        sys.exit(1)
