# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into
# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,
# +X the subject's left, origin on the floor) unless the description says otherwise.
# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
format: hanimcap-rig
version: 1
created_by: "hanimcap calib::ExampleRig"
description: "Example: 3 cameras in an arc in front of the subject (at -50, 0 and +50 degrees about +Y from +Z), 2.2 m from the centre, 2 m high, looking at (0, 1, 0); 1280x720, f about 820 px (the bundled recordings' rig). World = H-Anim frame."
cameras:
  - name: "cam0"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [821.4, 820.8, 641.9, 358.6]
    distortion: [-0.048, 0.0096, 0.0003, -0.0002, 0]
    T_world_cam:
      - [0.6427876096865395, -0.31699144602819396, 0.6973811812620266, -1.6852977748617517]
      - [0, -0.9103664774626048, -0.413802944301184, 2]
      - [0.766044443118978, 0.26598740544861027, -0.5851722919869425, 1.4141327413103868]
      - [0, 0, 0, 1]
  - name: "cam1"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [819.2, 819.7, 638.5, 361.2]
    distortion: [-0.05, 0.0101, -0.0002, 0.0003, 0]
    T_world_cam:
      - [1, -0, 0, 0]
      - [0, -0.9103664774626048, -0.413802944301184, 2]
      - [0, 0.41380294430118403, -0.9103664774626048, 2.2]
      - [0, 0, 0, 1]
  - name: "cam2"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [822.1, 821.5, 640.6, 357.9]
    distortion: [-0.047, 0.0093, 0.0002, 0.0001, 0]
    T_world_cam:
      - [0.6427876096865395, 0.31699144602819396, -0.6973811812620266, 1.6852977748617517]
      - [0, -0.9103664774626048, -0.413802944301184, 2]
      - [-0.766044443118978, 0.26598740544861027, -0.5851722919869425, 1.4141327413103868]
      - [0, 0, 0, 1]
