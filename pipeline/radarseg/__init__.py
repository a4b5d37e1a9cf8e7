"""Radar semantic segmentation: polar BEV labels from LiDAR, a polar U-Net, sliding-window inference, IoU.

Channel order everywhere is :data:`CLASSES` (vehicle, vegetation, building), i.e. LiDAR class ids 1, 2, 3.
"""

CLASSES: tuple[str, ...] = ("vehicle", "vegetation", "building")
