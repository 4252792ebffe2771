"""The pure core: the topic contract, sample time, ISO 8608, the road, the envelope, playback,
safety grading, drive signals and metrics. Imports no ROS and no other vbench floor.
"""
