# hanimcap rig. T_world_cam maps camera coordinates (OpenCV: x right, y down, z forward) into
# world coordinates, in metres; the world is the H-Anim frame (+Y up, +Z the subject's front,
# +X the subject's left, origin on the floor) unless the description says otherwise.
# Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
format: hanimcap-rig
version: 1
created_by: "hanimcap calib::ExampleRig"
description: "Example: 3 cameras 120 degrees apart, 2.3 m from the centre, 1.8 m high, looking at (0, 1, 0); 640x480, f about 430 px (the bundled recordings' rig). World = H-Anim frame."
cameras:
  - name: "cam0"
    model: pinhole-radtan
    image_size: [640, 480]
    intrinsics: [431.2, 430.8, 321.4, 239.1]
    distortion: [-0.06, 0.012, 0.0003, -0.0002, 0]
    T_world_cam:
      - [0.9999999999999999, -0, 0, 0]
      - [0, -0.944496796706159, -0.32852062494127277, 1.8]
      - [0, 0.3285206249412727, -0.944496796706159, 2.3]
      - [0, 0, 0, 1]
  - name: "cam1"
    model: pinhole-radtan
    image_size: [640, 480]
    intrinsics: [429.5, 429.9, 318.7, 241.2]
    distortion: [-0.058, 0.011, -0.0002, 0.0004, 0]
    T_world_cam:
      - [-0.49999999999999994, 0.28450720686628184, -0.8179582197405603, 1.9918584287042087]
      - [0, -0.944496796706159, -0.32852062494127277, 1.8]
      - [-0.8660254037844386, -0.16426031247063635, 0.4722483983530795, -1.15]
      - [0, 0, 0, 1]
  - name: "cam2"
    model: pinhole-radtan
    image_size: [640, 480]
    intrinsics: [430.6, 430.1, 320.2, 238.4]
    distortion: [-0.061, 0.0125, 0.0001, 0.0002, 0]
    T_world_cam:
      - [-0.49999999999999994, -0.28450720686628184, 0.8179582197405603, -1.9918584287042087]
      - [0, -0.944496796706159, -0.32852062494127277, 1.8]
      - [0.8660254037844386, -0.16426031247063635, 0.4722483983530795, -1.15]
      - [0, 0, 0, 1]
