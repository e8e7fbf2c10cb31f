# hanimcap AprilGrid for A3 paper (docs/CALIBRATION.md): 5 x 7 tags of 41 mm, ids 320-354. Print with
#   hanimcap board --board calib/boards/a3.yaml --out a3.pdf
# at 100 % (no fit-to-page), then check the 10 cm ruler and measure a black square: 41.0 mm.
# Do NOT print this page scaled up to A2 (or down to A4): the tag size in this file would be wrong.
# For A2 use a2.yaml, which is its own board.
# Board frame: x right, y up as printed, origin at the outer corner of tag 320 (bottom-left).
format: hanimcap-board
version: 1
family: tag36h11
rows: 7
cols: 5
tag_size_m: 0.041
spacing: 0.3
first_id: 320
border_bits: 1
paper: a3
