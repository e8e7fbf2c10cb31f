# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into
# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,
# +X the subject's left, origin on the floor) unless the description says otherwise.
# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
format: hanimcap-rig
version: 1
created_by: "hand-made: studio4 with equidistant fisheye lenses (the fisheye calibration figures, docs/BENCHMARKS.md)"
description: "Example: 4 cameras at the corners of a 3 x 3 m area (x, z = +-1.5 m), 2 m high, each looking at (0, 1, 0); 1280x720, equidistant fisheye, f about 500 px (146 deg across). World = H-Anim frame."
cameras:
  - name: "cam0"
    model: fisheye-equidistant
    image_size: [1280, 720]
    intrinsics: [500.3, 499.8, 641.2, 359.4]
    distortion: [0.02, -0.01, 0.004, -0.001]
    T_world_cam:
      - [0.7071067811865476, 0.3015113445777636, -0.6396021490668313, 1.5]
      - [0, -0.9045340337332909, -0.42640143271122083, 2]
      - [-0.7071067811865476, 0.3015113445777636, -0.6396021490668313, 1.5]
      - [0, 0, 0, 1]
  - name: "cam1"
    model: fisheye-equidistant
    image_size: [1280, 720]
    intrinsics: [498.7, 499.9, 638.5, 361.0]
    distortion: [0.02, -0.01, 0.004, -0.001]
    T_world_cam:
      - [0.7071067811865476, -0.3015113445777636, 0.6396021490668313, -1.5]
      - [0, -0.9045340337332909, -0.42640143271122083, 2]
      - [0.7071067811865476, 0.3015113445777636, -0.6396021490668313, 1.5]
      - [0, 0, 0, 1]
  - name: "cam2"
    model: fisheye-equidistant
    image_size: [1280, 720]
    intrinsics: [501.5, 501.0, 640.1, 357.9]
    distortion: [0.02, -0.01, 0.004, -0.001]
    T_world_cam:
      - [-0.7071067811865476, -0.3015113445777636, 0.6396021490668313, -1.5]
      - [0, -0.9045340337332909, -0.42640143271122083, 2]
      - [0.7071067811865476, -0.3015113445777636, 0.6396021490668313, -1.5]
      - [0, 0, 0, 1]
  - name: "cam3"
    model: fisheye-equidistant
    image_size: [1280, 720]
    intrinsics: [499.4, 499.1, 642.0, 360.3]
    distortion: [0.02, -0.01, 0.004, -0.001]
    T_world_cam:
      - [-0.7071067811865476, 0.3015113445777636, -0.6396021490668313, 1.5]
      - [0, -0.9045340337332909, -0.42640143271122083, 2]
      - [-0.7071067811865476, -0.3015113445777636, 0.6396021490668313, -1.5]
      - [0, 0, 0, 1]
