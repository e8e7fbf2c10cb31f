# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into
# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,
# +X the subject's left, origin on the floor) unless the description says otherwise.
# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
format: hanimcap-rig
version: 1
created_by: "hanimcap calib::ExampleRig"
description: "Example: 1 camera at (0, 1.2, 3) in front of the subject, looking at (0, 1, 0); 1280x720, f about 900 px. World = H-Anim frame."
cameras:
  - name: "cam0"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [900.5, 900.1, 640.7, 358.9]
    distortion: [-0.05, 0.01, 0, 0, 0]
    T_world_cam:
      - [1, -0, 0, 0]
      - [0, -0.9977851578566089, -0.06651901052377392, 1.2]
      - [0, 0.06651901052377393, -0.997785157856609, 3]
      - [0, 0, 0, 1]
