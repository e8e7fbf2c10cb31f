# hanimcap AprilGrid for A2 paper (docs/CALIBRATION.md): 5 x 7 tags of 60 mm, ids 360-394, for rigs
# whose cameras stand 2-4 m away. Print with
#   hanimcap board --board calib/boards/a2.yaml --out a2.pdf
# at 100 % (no fit-to-page), then check the 10 cm ruler and measure a black square: 60.0 mm.
# Board frame: x right, y up as printed, origin at the outer corner of tag 360 (bottom-left).
format: hanimcap-board
version: 1
family: tag36h11
rows: 7
cols: 5
tag_size_m: 0.06
spacing: 0.3
first_id: 360
border_bits: 1
paper: a2
