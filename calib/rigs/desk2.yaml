# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into
# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,
# +X the subject's left, origin on the floor) unless the description says otherwise.
# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
format: hanimcap-rig
version: 1
created_by: "hanimcap calib::ExampleRig"
description: "Example: 2 cameras 0.6 m apart on a desk 2.5 m in front of the subject (+Z), 1.2 m high, converging on (0, 1, 0); 1280x720, f about 800 px. World = H-Anim frame."
cameras:
  - name: "cam0"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [800.8, 800.3, 641.1, 359]
    distortion: [-0.05, 0.01, 0.0002, -0.0001, 0]
    T_world_cam:
      - [0.9928768384869221, -0.009434008910012621, 0.11877113736973437, -0.3]
      - [0, -0.9968602748246672, -0.07918075824648957, 1.2]
      - [0.11914522061843064, 0.07861674091677184, -0.9897594780811197, 2.5]
      - [0, 0, 0, 1]
  - name: "cam1"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [799.6, 799.2, 638.4, 360.6]
    distortion: [-0.051, 0.0102, -0.0003, 0.0002, 0]
    T_world_cam:
      - [0.9928768384869221, 0.009434008910012621, -0.11877113736973437, 0.3]
      - [0, -0.9968602748246672, -0.07918075824648957, 1.2]
      - [-0.11914522061843064, 0.07861674091677184, -0.9897594780811197, 2.5]
      - [0, 0, 0, 1]
