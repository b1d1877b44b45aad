"""The kinematic Roomba simulator and the run/observe stages built on it."""
