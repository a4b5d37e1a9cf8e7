"""LiDAR labels for free: ground removal, radar-FOV filter, segmenters, Algorithm 1 refinement, metrics."""
