"""rosbags' Writer for every bag spfp writes (the recorder, reindex, the embedded run): metadata.yaml names
the ROS distribution of the messages, as rosbag2 does (`ROS Distro: jazzy` in `bag info`), where rosbags
names itself. The storage file's own copy of the metadata (MCAP) or its schema table (SQLite) keeps
rosbags' word: rosbag2 and rosbags read the folder's metadata.yaml."""

from __future__ import annotations

from rosbags.rosbag2 import Writer

ROS_DISTRO = "jazzy"  # the distribution of the rclpy wheels and message definitions in requirements.txt


class JazzyWriter(Writer):
    def close(self) -> None:
        super().close()
        text = self.metapath.read_text()
        fixed = text.replace("\n  ros_distro: rosbags\n", f"\n  ros_distro: {ROS_DISTRO}\n")
        if fixed != text:
            tmp = self.metapath.with_suffix(".yaml.tmp")
            tmp.write_text(fixed)
            tmp.replace(self.metapath)
