"""ROS 2 bags as MCAP: the one writer and reader of the project.

A bag is a folder `<folder>/<name>.mcap` + `<folder>/metadata.yaml` in the ros2 bag layout
(rosbag2 metadata version 9, storage `mcap`), readable by `ros2 bag`, Foxglove, PlotJuggler,
mcap-ros2-support and rosbags:

- MCAP profile `ros2`; one schema per type, encoding `ros2msg`, whose text is the full concatenated
  definition taken from the installed interface files (`share/<pkg>/msg/<Type>.msg`): the main
  definition, then for every nested type a line of 80 `=`, a line `MSG: pkg/Type` and its text,
  the way rosbag2 writes it;
- one channel per topic, message encoding `cdr` (rclpy serialization), channel metadata
  `offered_qos_profiles` (YAML, rosbag2's format) and `topic_type_hash` (RIHS01 hash from the
  installed type description);
- a metadata record `rosbag2` with `serialized_metadata` (the bag metadata as YAML) and `ROS_DISTRO`;
- zstd-compressed chunks, closed when they reach `chunk_size_bytes` or when `chunk_period_s` of
  wall time has passed since the chunk's first message, so a process killed with SIGKILL loses at
  most about `chunk_period_s` of data; statistics, chunk and message indexes in the summary.

    with BagWriter('runs/hover') as bag:                       # runs/hover/hover.mcap
        bag.write('/flap/pose', pose_msg, t_ns)                 # QoS class from the contract
        bag.write_serialized('/chatter', 'std_msgs/msg/String', cdr_bytes, t_ns)

    reader = open_bag('runs/hover')                             # folder or .mcap
    reader.topics()                                             # {'/flap/pose': 'geometry_msgs/msg/PoseStamped'}
    for topic, t_ns, msg in reader.messages(['/flap/pose']):    # msg: the installed rclpy class
        ...

`BackgroundBagWriter` (same arguments and writing methods) does BagWriter's work in a forked child
process fed in batches: the embedded runner uses it, so the MCAP library's per-message Python work
is off the simulation's step.

Times are integer nanoseconds (the log time of each message; for the recorder, the node clock at
receipt, i.e. simulation time under use_sim_time; for the embedded runner, simulation time).
A file without its summary (writer killed) reads up to its last complete chunk; `reader.truncated`
then says so; a damaged chunk in such a file is skipped (`reader.skipped`) and the reading goes on
with the next intact chunk (bag.scan). Anything that is not an MCAP file raises `BagError` naming the file.
"""
from __future__ import annotations

from .background import BackgroundBagWriter
from .cli import info_text
from .qos import qos_dict
from .reader import BagReader, TopicInfo, open_bag
from .recover import Recovery, recover_bag
from .types import BagError, message_class, message_definition, normalize_type, type_hash, type_name_of
from .writer import BagWriter

__all__ = ['BackgroundBagWriter', 'BagError', 'BagReader', 'BagWriter', 'TopicInfo', 'message_class', 'message_definition', 'normalize_type',
           'info_text', 'open_bag', 'qos_dict', 'Recovery', 'recover_bag', 'type_hash', 'type_name_of']
