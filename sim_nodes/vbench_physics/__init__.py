"""The simulated bench's physics: the quarter-car, the suspensions and the sensors (numba).
Imports the core only.
"""
