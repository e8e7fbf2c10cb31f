# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into
# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,
# +X the subject's left, origin on the floor) unless the description says otherwise.
# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
format: hanimcap-rig
version: 1
created_by: "hanimcap calib::ExampleRig"
description: "Example: 4 cameras on the diagonals of a 2.8 x 2.8 m area, 2 m from the centre, 1.3 m high, each looking at (0, 1, 0); 1280x720, f about 870 px (tags of 17-40 px). World = H-Anim frame."
cameras:
  - name: "cam0"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [871.3, 870.7, 641.6, 358.8]
    distortion: [-0.045, 0.009, 0.0003, -0.0002, 0]
    T_world_cam:
      - [0.7071067811865474, 0.10489254019125982, -0.6992836012750655, 1.4142135623730951]
      - [0, -0.9889363528682975, -0.14834045293024462, 1.3]
      - [-0.7071067811865474, 0.10489254019125982, -0.6992836012750655, 1.4142135623730951]
      - [0, 0, 0, 1]
  - name: "cam1"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [868.9, 869.4, 638.2, 360.9]
    distortion: [-0.047, 0.0098, -0.0002, 0.0004, 0]
    T_world_cam:
      - [0.7071067811865474, -0.10489254019125982, 0.6992836012750655, -1.4142135623730951]
      - [0, -0.9889363528682975, -0.14834045293024462, 1.3]
      - [0.7071067811865474, 0.10489254019125982, -0.6992836012750655, 1.4142135623730951]
      - [0, 0, 0, 1]
  - name: "cam2"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [872.4, 871.8, 640.5, 357.3]
    distortion: [-0.044, 0.0088, 0.0002, 0.0001, 0]
    T_world_cam:
      - [-0.7071067811865474, -0.10489254019125982, 0.6992836012750655, -1.4142135623730951]
      - [0, -0.9889363528682975, -0.14834045293024462, 1.3]
      - [0.7071067811865474, -0.10489254019125982, 0.6992836012750655, -1.4142135623730951]
      - [0, 0, 0, 1]
  - name: "cam3"
    model: pinhole-radtan
    image_size: [1280, 720]
    intrinsics: [869.6, 870.1, 639.1, 361.7]
    distortion: [-0.046, 0.0093, -0.0003, -0.0001, 0]
    T_world_cam:
      - [-0.7071067811865474, 0.10489254019125982, -0.6992836012750655, 1.4142135623730951]
      - [0, -0.9889363528682975, -0.14834045293024462, 1.3]
      - [-0.7071067811865474, -0.10489254019125982, 0.6992836012750655, -1.4142135623730951]
      - [0, 0, 0, 1]
