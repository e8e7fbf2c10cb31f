# hanimcap marker set: AprilTags stuck at H-Anim sites. Lengths in metres, humanoid rest
# coordinates (+x the subject's left, +y up, +z front); see docs/MARKERS.md.
format: hanimcap-markers
version: 1
name: "default-loa1"
description: "hanimcap's LOA 1 set: 57 tag36h11 tags, ids 0-56 (docs/MARKERS.md)"
tags:
  - {family: tag36h11, id: 0, size: 0.05, site: sellion, offset: [0, 0.045, -0.005], normal: [0, 0.33035042472810605, 0.9438583563660174], standoff: 0.003}
  - {family: tag36h11, id: 1, size: 0.05, site: l_tragion, offset: [0, 0.045, 0], normal: [0.9889363528682975, 0.14834045293024462, 0], standoff: 0.003}
  - {family: tag36h11, id: 2, size: 0.05, site: r_tragion, offset: [0, 0.045, 0], normal: [-0.9889363528682975, 0.14834045293024462, 0], standoff: 0.003}
  - {family: tag36h11, id: 3, size: 0.05, site: nuchale, offset: [0, 0.06, -0.005], normal: [0, 0.24253562503633297, -0.9701425001453319], standoff: 0.003}
  - {family: tag36h11, id: 4, size: 0.05, site: skull_tip, normal: [0, 1, 0], standoff: 0.003}
  - {family: tag36h11, id: 5, size: 0.06, site: suprasternale, offset: [0, -0.06, 0.025], normal: [0, 0.19611613513818402, 0.9805806756909201], standoff: 0.003}
  - {family: tag36h11, id: 6, size: 0.06, site: substernale, offset: [0, 0.01, 0], normal: [0, 0, 1], standoff: 0.003}
  - {family: tag36h11, id: 7, size: 0.06, site: navel, offset: [0, 0.02, 0], normal: [0, 0, 1], standoff: 0.003}
  - {family: tag36h11, id: 8, size: 0.06, site: cervicale, offset: [0, -0.07, -0.005], normal: [0, 0.14834045293024462, -0.9889363528682975], standoff: 0.003}
  - {family: tag36h11, id: 9, size: 0.06, site: rib10_midspine, offset: [0, 0.02, 0], normal: [0, 0, -1], standoff: 0.003}
  - {family: tag36h11, id: 10, size: 0.06, site: waist_preferred_post, offset: [0, -0.01, 0], normal: [0, -0.09950371902099893, -0.9950371902099893], standoff: 0.003}
  - {family: tag36h11, id: 11, size: 0.06, site: l_rib10, offset: [0.015, 0, -0.05], normal: [0.9438583563660174, 0, 0.33035042472810605], standoff: 0.003}
  - {family: tag36h11, id: 12, size: 0.06, site: r_rib10, offset: [-0.015, 0, -0.05], normal: [-0.9438583563660174, 0, 0.33035042472810605], standoff: 0.003}
  - {family: tag36h11, id: 13, size: 0.06, site: l_asis, offset: [0, -0.01, 0], normal: [0.33035042472810605, 0, 0.9438583563660174], standoff: 0.003}
  - {family: tag36h11, id: 14, size: 0.06, site: r_asis, offset: [0, -0.01, 0], normal: [-0.33035042472810605, 0, 0.9438583563660174], standoff: 0.003}
  - {family: tag36h11, id: 15, size: 0.06, site: l_psis, offset: [0, -0.02, 0], normal: [0.2873478855663454, 0, -0.9578262852211513], standoff: 0.003}
  - {family: tag36h11, id: 16, size: 0.06, site: r_psis, offset: [0, -0.02, 0], normal: [-0.2873478855663454, 0, -0.9578262852211513], standoff: 0.003}
  - {family: tag36h11, id: 17, size: 0.06, site: l_iliocristale, offset: [0, -0.03, 0], normal: [1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 18, size: 0.06, site: r_iliocristale, offset: [0, -0.03, 0], normal: [-1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 19, size: 0.06, site: l_trochanterion, segment: l_thigh, offset: [0, -0.13, 0], normal: [0.9950371902099893, 0, 0.09950371902099893], standoff: 0.003}
  - {family: tag36h11, id: 20, size: 0.06, site: l_femoral_lateral_epicn, offset: [-0.01, 0.16, 0.05], normal: [0.4472135954999579, 0, 0.8944271909999159], standoff: 0.003}
  - {family: tag36h11, id: 21, size: 0.05, site: l_knee_crease, offset: [0, 0.18, -0.03], normal: [0.19611613513818402, 0, -0.9805806756909201], standoff: 0.003}
  - {family: tag36h11, id: 22, size: 0.05, site: l_lateral_malleolus, segment: l_calf, offset: [0.006, 0.24, 0.03], normal: [0.9805806756909201, 0, 0.19611613513818402], standoff: 0.003}
  - {family: tag36h11, id: 23, size: 0.05, site: l_femoral_medial_epicn, segment: l_calf, offset: [0.035, -0.16, 0.03], normal: [0, 0, 1], standoff: 0.003}
  - {family: tag36h11, id: 24, size: 0.05, site: l_knee_crease, segment: l_calf, offset: [0, -0.16, -0.03], normal: [0, 0, -1], standoff: 0.003}
  - {family: tag36h11, id: 25, size: 0.04, site: l_lateral_malleolus, offset: [0.005, 0.01, 0], normal: [1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 26, size: 0.04, site: l_calcaneous_post, offset: [0, 0.04, 0], normal: [0, 0.09950371902099893, -0.9950371902099893], standoff: 0.003}
  - {family: tag36h11, id: 27, size: 0.04, site: l_medial_malleolus, offset: [-0.005, 0.01, 0], normal: [-1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 28, size: 0.04, site: l_digit2, offset: [0, 0.037, -0.045], normal: [0, 0.9701425001453319, 0.24253562503633297], standoff: 0.003}
  - {family: tag36h11, id: 29, size: 0.04, site: l_metatarsal_pha5, offset: [0.003, 0.022, -0.01], normal: [0.9805806756909201, 0.19611613513818402, 0], standoff: 0.003}
  - {family: tag36h11, id: 30, size: 0.05, site: l_humeral_lateral_epicn, offset: [0, 0.14, 0], normal: [1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 31, size: 0.05, site: l_humeral_lateral_epicn, offset: [-0.025, 0.12, 0.095], normal: [0.2873478855663454, 0, 0.9578262852211513], standoff: 0.003}
  - {family: tag36h11, id: 32, size: 0.05, site: l_humeral_lateral_epicn, offset: [-0.025, 0.15, 0.01], normal: [0.2873478855663454, 0, -0.9578262852211513], standoff: 0.003}
  - {family: tag36h11, id: 33, size: 0.05, site: l_radiale, offset: [0.001, -0.08, 0], normal: [1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 34, size: 0.05, site: l_olecranon, offset: [0, -0.09, 0.01], normal: [0, 0, -1], standoff: 0.003}
  - {family: tag36h11, id: 35, size: 0.05, site: l_radial_styloid, offset: [-0.01, 0.07, 0.025], normal: [0.19611613513818402, 0, 0.9805806756909201], standoff: 0.003}
  - {family: tag36h11, id: 36, size: 0.04, site: l_metacarpal_pha2, offset: [0.012, 0.005, -0.04], normal: [1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 37, size: 0.04, site: l_metacarpal_pha2, offset: [-0.01, 0.01, 0.012], normal: [0, 0, 1], standoff: 0.003}
  - {family: tag36h11, id: 38, size: 0.06, site: r_trochanterion, segment: r_thigh, offset: [-0, -0.13, 0], normal: [-0.9950371902099893, 0, 0.09950371902099893], standoff: 0.003}
  - {family: tag36h11, id: 39, size: 0.06, site: r_femoral_lateral_epicn, offset: [0.01, 0.16, 0.05], normal: [-0.4472135954999579, 0, 0.8944271909999159], standoff: 0.003}
  - {family: tag36h11, id: 40, size: 0.05, site: r_knee_crease, offset: [-0, 0.18, -0.03], normal: [-0.19611613513818402, 0, -0.9805806756909201], standoff: 0.003}
  - {family: tag36h11, id: 41, size: 0.05, site: r_lateral_malleolus, segment: r_calf, offset: [-0.006, 0.24, 0.03], normal: [-0.9805806756909201, 0, 0.19611613513818402], standoff: 0.003}
  - {family: tag36h11, id: 42, size: 0.05, site: r_femoral_medial_epicn, segment: r_calf, offset: [-0.035, -0.16, 0.03], normal: [-0, 0, 1], standoff: 0.003}
  - {family: tag36h11, id: 43, size: 0.05, site: r_knee_crease, segment: r_calf, offset: [-0, -0.16, -0.03], normal: [-0, 0, -1], standoff: 0.003}
  - {family: tag36h11, id: 44, size: 0.04, site: r_lateral_malleolus, offset: [-0.005, 0.01, 0], normal: [-1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 45, size: 0.04, site: r_calcaneous_post, offset: [-0, 0.04, 0], normal: [-0, 0.09950371902099893, -0.9950371902099893], standoff: 0.003}
  - {family: tag36h11, id: 46, size: 0.04, site: r_medial_malleolus, offset: [0.005, 0.01, 0], normal: [1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 47, size: 0.04, site: r_digit2, offset: [-0, 0.037, -0.045], normal: [-0, 0.9701425001453319, 0.24253562503633297], standoff: 0.003}
  - {family: tag36h11, id: 48, size: 0.04, site: r_metatarsal_pha5, offset: [-0.003, 0.022, -0.01], normal: [-0.9805806756909201, 0.19611613513818402, 0], standoff: 0.003}
  - {family: tag36h11, id: 49, size: 0.05, site: r_humeral_lateral_epicn, offset: [-0, 0.14, 0], normal: [-1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 50, size: 0.05, site: r_humeral_lateral_epicn, offset: [0.025, 0.12, 0.095], normal: [-0.2873478855663454, 0, 0.9578262852211513], standoff: 0.003}
  - {family: tag36h11, id: 51, size: 0.05, site: r_humeral_lateral_epicn, offset: [0.025, 0.15, 0.01], normal: [-0.2873478855663454, 0, -0.9578262852211513], standoff: 0.003}
  - {family: tag36h11, id: 52, size: 0.05, site: r_radiale, offset: [-0.001, -0.08, 0], normal: [-1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 53, size: 0.05, site: r_olecranon, offset: [-0, -0.09, 0.01], normal: [-0, 0, -1], standoff: 0.003}
  - {family: tag36h11, id: 54, size: 0.05, site: r_radial_styloid, offset: [0.01, 0.07, 0.025], normal: [-0.19611613513818402, 0, 0.9805806756909201], standoff: 0.003}
  - {family: tag36h11, id: 55, size: 0.04, site: r_metacarpal_pha2, offset: [-0.012, 0.005, -0.04], normal: [-1, 0, 0], standoff: 0.003}
  - {family: tag36h11, id: 56, size: 0.04, site: r_metacarpal_pha2, offset: [0.01, 0.01, 0.012], normal: [-0, 0, 1], standoff: 0.003}
