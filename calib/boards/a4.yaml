# hanimcap AprilGrid for A4 paper (docs/CALIBRATION.md): 4 x 5 tags of 38 mm, ids 300-319 (above the
# body markers' ids, so that a board and a suit can share a view). Print with
#   hanimcap board --board calib/boards/a4.yaml --out a4.pdf
# at 100 % (no fit-to-page), then check the 10 cm ruler and measure a black square: 38.0 mm.
# Board frame: x right, y up as printed, origin at the outer corner of tag 300 (bottom-left).
format: hanimcap-board
version: 1
family: tag36h11
rows: 5
cols: 4
tag_size_m: 0.038
spacing: 0.3
first_id: 300
border_bits: 1
paper: a4
