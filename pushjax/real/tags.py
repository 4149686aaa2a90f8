"""The AprilTags of the set-up (family 36h11): ids, sizes and print conventions, in one place for
the simulated scene (``sim_scene``) and the command line. Units: m."""
from __future__ import annotations

TAG_THICKNESS_M = 0.0005     # a printed tag on card
TAG_CELLS = 8                # 36h11: 6 data cells + 1 border cell each side
TAG_MARGIN_CELLS = 1         # white quiet zone, in cells, on every side of the black square
OBJECT_TAG_ID = 0            # simulated object: top face
HAND_TAG_ID = 1              # on the hand's +x face (hand-eye calibration)
SIDE_TAG_IDS = (2, 3, 4, 5)  # simulated object: +x, +y, -x, -y faces
SIM_TAG_IDS = (OBJECT_TAG_ID, HAND_TAG_ID, *SIDE_TAG_IDS)
TARGET_TAG_ID = 6            # the target's tag: after the object (0, sides 2-5) and hand (1) tags
TARGET_TAG_SIZE_M = 0.04     # black square of the printed target tag
