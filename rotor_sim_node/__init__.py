"""ROS 2 adapter of rotor-sim: the node, the MCAP recorder, the Rerun sink and the replay.

Nothing in here owns physics: every command calls into :mod:`solver`.
"""
