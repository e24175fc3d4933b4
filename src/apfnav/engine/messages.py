"""ROS-shaped messages as plain dataclasses: ``Twist``, ``Odometry``, ``LaserScan``.

Field for field like ``geometry_msgs/Twist``, ``nav_msgs/Odometry`` and
``sensor_msgs/LaserScan`` (with their parts ``std_msgs/Header``, ``geometry_msgs/Vector3``,
``Point``, ``Quaternion``, ``Pose``, ``PoseWithCovariance`` and ``TwistWithCovariance``), with
no ROS dependency: a ROS 2 node copies the fields across one to one
(``msg.twist.twist.linear.x = odom.twist.twist.linear.x``, ...). Units are ROS's: metres,
radians, seconds, a right-handed frame with ``x`` forward and ``z`` up. The README's section
"Driving a robot step by step" has the mapping table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Header",
    "LaserScan",
    "Odometry",
    "Point",
    "Pose",
    "PoseWithCovariance",
    "Quaternion",
    "Time",
    "Twist",
    "TwistWithCovariance",
    "Vector3",
]


@dataclass
class Time:
    """``builtin_interfaces/Time``: whole seconds and nanoseconds."""

    sec: int = 0
    nanosec: int = 0

    @classmethod
    def from_seconds(cls, t: float) -> Time:
        """The time ``t`` (seconds, ``t >= 0``) as ``sec`` and ``nanosec``."""
        ns = round(t * 1e9)
        return cls(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def seconds(self) -> float:
        """The time in seconds."""
        return self.sec + self.nanosec * 1e-9


@dataclass
class Header:
    """``std_msgs/Header``: the time stamp and the frame the data is in."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Vector3:
    """``geometry_msgs/Vector3``."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass
class Point:
    """``geometry_msgs/Point``."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass
class Quaternion:
    """``geometry_msgs/Quaternion`` (the identity by default)."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    w: float = 1.0

    @classmethod
    def from_yaw(cls, yaw: float) -> Quaternion:
        """The rotation by ``yaw`` radians about ``z``."""
        return cls(z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))

    def yaw(self) -> float:
        """The rotation about ``z``, radians in ``[-pi, pi]`` (ZYX Euler angles' yaw)."""
        return math.atan2(
            2.0 * (self.w * self.z + self.x * self.y),
            1.0 - 2.0 * (self.y * self.y + self.z * self.z),
        )


@dataclass
class Pose:
    """``geometry_msgs/Pose``."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance:
    """``geometry_msgs/PoseWithCovariance`` (the covariance: 36 numbers, row-major 6x6)."""

    pose: Pose = field(default_factory=Pose)
    covariance: list[float] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist:
    """``geometry_msgs/Twist``: a linear and an angular velocity."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistWithCovariance:
    """``geometry_msgs/TwistWithCovariance``."""

    twist: Twist = field(default_factory=Twist)
    covariance: list[float] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Odometry:
    """``nav_msgs/Odometry``: the pose in ``header.frame_id``, the twist in ``child_frame_id``.

    As in ROS, the twist is in the robot's own frame (``linear.x`` forward, ``linear.y``
    to its left, ``angular.z`` its turn rate).
    """

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)

    @classmethod
    def from_state(
        cls,
        x: float,
        y: float,
        yaw: float = 0.0,
        *,
        vx: float = 0.0,
        vy: float = 0.0,
        wz: float = 0.0,
        t: float = 0.0,
    ) -> Odometry:
        """An odometry message of a planar robot.

        Parameters
        ----------
        x, y, yaw : float
            The pose (metres, radians).
        vx, vy, wz : float
            The twist in the robot's frame: forward and leftward speed, turn rate.
        t : float
            The stamp, seconds.

        Returns
        -------
        Odometry
            The message.
        """
        return cls(
            header=Header(stamp=Time.from_seconds(t)),
            pose=PoseWithCovariance(
                pose=Pose(position=Point(x=x, y=y), orientation=Quaternion.from_yaw(yaw))
            ),
            twist=TwistWithCovariance(
                twist=Twist(linear=Vector3(x=vx, y=vy), angular=Vector3(z=wz))
            ),
        )


@dataclass
class LaserScan:
    """``sensor_msgs/LaserScan``: one sweep of a planar range finder.

    Beam ``n`` points at ``angle_min + n * angle_increment`` in the sensor's frame; a range
    outside ``[range_min, range_max]`` is no return.
    """

    header: Header = field(default_factory=Header)
    angle_min: float = 0.0
    angle_max: float = 0.0
    angle_increment: float = 0.0
    time_increment: float = 0.0
    scan_time: float = 0.0
    range_min: float = 0.0
    range_max: float = 0.0
    ranges: list[float] = field(default_factory=list)
    intensities: list[float] = field(default_factory=list)

    def angles(self) -> NDArray[np.float64]:
        """Every beam's angle in the sensor's frame, radians, shape ``(len(ranges),)``."""
        return self.angle_min + self.angle_increment * np.arange(len(self.ranges))

    def points(self) -> NDArray[np.float64]:
        """The returns as points in the sensor's frame, shape ``(n, 2)`` (no-returns dropped)."""
        r = np.asarray(self.ranges, dtype=np.float64)
        a = self.angles()
        hit = np.isfinite(r) & (r >= self.range_min) & (r <= self.range_max)
        return np.column_stack([r[hit] * np.cos(a[hit]), r[hit] * np.sin(a[hit])])
