%YAML:1.0
# roft: EuRoC MAV, monocular cam0 + IMU, in the VINS-Mono config dialect (camera inline).
# Camera and extrinsic from EuRoC's mav0/cam0/sensor.yaml (T_BS, intrinsics, radial-tangential).
# IMU noise: VINS-Mono's values for EuRoC (inflated over the ADIS16448 datasheet figures that
# Kalibr's imu chain lists: acc_n 2.0e-3, gyr_n 1.6968e-4, acc_w 3.0e-3, gyr_w 1.9393e-5), so that
# results compare with VINS-Mono's published runs.

model_type: PINHOLE
camera_name: euroc_cam0
image_width: 752
image_height: 480
distortion_parameters:
   k1: -2.8340811e-01
   k2: 7.395907e-02
   p1: 1.9359e-04
   p2: 1.76187114e-05
projection_parameters:
   fx: 4.58654e+02
   fy: 4.57296e+02
   cx: 3.67215e+02
   cy: 2.48375e+02

# Camera pose in the body (IMU) frame: EuRoC's T_BS of cam0, as a 4x4 rigid transform.
body_T_cam0: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
          0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,
          -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
          0.0, 0.0, 0.0, 1.0]
estimate_extrinsic: 0

# Front end
max_cnt: 150
min_dist: 30
freq: 10
F_threshold: 1.0
equalize: 1
flow_back: 0

# Estimator
# VINS-Mono has 0.04 s: a wall-clock bound makes results depend on the machine's load (a KLT run
# scored 0.009 m under load and 0.026 m alone on identical tracks, docs/estimator.md). roft's
# configs bound the time far above any solve (an update takes 10-60 ms here, rarely 0.5 s), so only
# max_num_iterations ends a solve and a run is reproducible.
max_solver_time: 10.0
max_num_iterations: 8
keyframe_parallax: 10.0
# roft's failure bound (not a VINS key): a newest state faster than this resets the estimator.
# EuRoC's MAV flies at up to 2.3 m/s, the generator's aggressive presets at up to 3.2 m/s.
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
acc_n: 0.08
gyr_n: 0.004
acc_w: 0.00004
gyr_w: 2.0e-6
g_norm: 9.81007

# Camera-IMU clock offset (EuRoC's cameras and IMU are hardware-synchronised)
estimate_td: 0
td: 0.0
