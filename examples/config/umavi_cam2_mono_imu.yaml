%YAML:1.0
# roft: UMA-VI (University of Malaga; Zuniga-Noel et al., IJRR 2020), monocular cam2 + IMU, in the
# VINS-Fusion config dialect. Values from the UMA-VI calibration as given in the project's
# shared/data/uma_vi/ (umavi_parking-eng1_SunOver_hybrid_frontend.yaml and umavi_cam2_pinhole.yaml):
# the camera file, body_T_cam0, the IMU (XSens) noise densities and the camera-IMU time offset.

cam0_calib: "umavi_cam2_pinhole.yaml"
image_width: 752
image_height: 480

body_T_cam0: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [-0.9996891001069981, -0.024321238097913023, 0.005493678607751144, 0.11425322792996404,
           0.024372821606514775, -0.9996575482196979, 0.009526376767667806, -0.013218431734117795,
           0.005260104010154635, 0.009657311466820284, 0.9999395319923278, -0.03159608818108305,
           0, 0, 0, 1]
estimate_extrinsic: 0

# Front end (VINS-Mono defaults)
max_cnt: 150
min_dist: 30
freq: 10
F_threshold: 1.0
equalize: 1
flow_back: 0

# Estimator (VINS-Mono defaults)
# VINS-Mono has 0.04 s: a wall-clock bound makes results depend on the machine's load (a KLT run
# scored 0.009 m under load and 0.026 m alone on identical tracks, docs/estimator.md). roft's
# configs bound the time far above any solve (an update takes 10-60 ms here, rarely 0.5 s), so only
# max_num_iterations ends a solve and a run is reproducible.
max_solver_time: 10.0
max_num_iterations: 8
keyframe_parallax: 10.0
# roft's failure bound (not a VINS key): a newest state faster than this resets the estimator.
# UMA-VI's hand-held sequences are walked (about 1-2 m/s); raise it for the car sequences.
max_speed: 6.0
# roft's initialization check (not a VINS key): an attempt whose scale has a relative standard
# deviation above this is refused and retried (docs/estimator.md, failure detection).
init_max_scale_rel_std: 0.2
# roft's key (not VINS'): the feature positions' standard deviation, px at the virtual focal length
# 460, which weighs the reprojection residuals (VINS-Mono: 1.5, fixed in its code).
pixel_sigma: 1.5
# roft's key (not VINS'): 1 keeps a frame as a keyframe when dropping it would leave an IMU factor
# longer than 10 s, the longest the estimator uses (a standstill without parallax; VINS-Mono: 0;
# docs/estimator.md, "A standstill longer than 10 s").
keep_imu_chain: 1

# IMU
acc_n: 0.1
gyr_n: 0.01
acc_w: 0.001
gyr_w: 0.0001
g_norm: 9.81007

# Camera-IMU clock offset (from the UMA-VI calibration)
estimate_td: 0
td: 0.00534915928352496
