# hanimcap AprilGrid board (docs/CALIBRATION.md). Board frame: x right, y up as printed, origin
# at the outer corner of the first tag (bottom-left); ids increase along x, then y.
format: hanimcap-board
version: 1
family: "tag36h11"
rows: 7
cols: 5
tag_size_m: 0.06
spacing: 0.3
first_id: 360
border_bits: 1
paper: "a2"
