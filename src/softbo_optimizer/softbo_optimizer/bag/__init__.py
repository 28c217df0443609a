"""rosbag2-layout MCAP bags: writing (crash-safe, per-trial flush), reading (also truncated
files), and the metadata rosbag2 in ROS 2 Jazzy keeps beside and inside them."""

from .reader import BagMessage, BagReader, BagReadError
from .writer import BagWriteError, BagWriter

__all__ = ['BagMessage', 'BagReader', 'BagReadError', 'BagWriteError', 'BagWriter']
