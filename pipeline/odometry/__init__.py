"""CFEAR-3 radar odometry: k-strongest filtering, oriented surface points, scan-to-keyframes registration."""
