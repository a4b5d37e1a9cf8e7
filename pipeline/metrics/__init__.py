"""Evaluation metrics (KITTI drift, ...): pure functions on arrays."""
