# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into
# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,
# +X the subject's left, origin on the floor) unless the description says otherwise.
# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
format: hanimcap-rig
version: 1
created_by: "hanimcap calib::ExampleRig"
description: "Example: 4 cameras at the corners of a 3 x 3 m area (x, z = +-1.5 m), 2 m high, each looking at (0, 1, 0); 1280x720, f about 800 px. World = H-Anim frame."
cameras:
  - name: "cam0"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [801.2, 800.6, 642.3, 358.1]
    distortion: [-0.05, 0.01, 0.0004, -0.0003, 0]
    T_world_cam:
      - [0.7071067811865476, 0.3015113445777636, -0.6396021490668313, 1.5]
      - [0, -0.9045340337332909, -0.42640143271122083, 2]
      - [-0.7071067811865476, 0.3015113445777636, -0.6396021490668313, 1.5]
      - [0, 0, 0, 1]
  - name: "cam1"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [798.5, 798.9, 637.8, 361.4]
    distortion: [-0.048, 0.0095, -0.0002, 0.0005, 0]
    T_world_cam:
      - [0.7071067811865476, -0.3015113445777636, 0.6396021490668313, -1.5]
      - [0, -0.9045340337332909, -0.42640143271122083, 2]
      - [0.7071067811865476, 0.3015113445777636, -0.6396021490668313, 1.5]
      - [0, 0, 0, 1]
  - name: "cam2"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [803, 802.2, 640.9, 356.7]
    distortion: [-0.052, 0.011, 0.0003, 0.0001, 0]
    T_world_cam:
      - [-0.7071067811865476, -0.3015113445777636, 0.6396021490668313, -1.5]
      - [0, -0.9045340337332909, -0.42640143271122083, 2]
      - [0.7071067811865476, -0.3015113445777636, 0.6396021490668313, -1.5]
      - [0, 0, 0, 1]
  - name: "cam3"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [799.4, 799.9, 638.6, 362.2]
    distortion: [-0.049, 0.0105, -0.0004, -0.0002, 0]
    T_world_cam:
      - [-0.7071067811865476, 0.3015113445777636, -0.6396021490668313, 1.5]
      - [0, -0.9045340337332909, -0.42640143271122083, 2]
      - [-0.7071067811865476, -0.3015113445777636, 0.6396021490668313, -1.5]
      - [0, 0, 0, 1]
