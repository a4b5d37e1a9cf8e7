"""Dataset readers and writers (Boreas, Oxford Radar RobotCar, SemanticKITTI labels)."""
