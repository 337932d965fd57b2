"""builtin_interfaces Duration/Time ⇄ integer nanoseconds (exact round trip) or seconds.

Integer nanoseconds are the one exact representation of a stamp; seconds as a float lose the last
digits after ~100 days, so the simulator works in ns and only user-facing values are in seconds.
"""
from __future__ import annotations

from builtin_interfaces.msg import Duration, Time

__all__ = ["NS", "duration_to_ns", "ns_to_duration", "time_to_ns", "ns_to_time",
           "duration_msg", "duration_to_seconds"]

#: Nanoseconds per second.
NS = 1_000_000_000


def duration_to_ns(duration: Duration) -> int:
    return int(duration.sec) * NS + int(duration.nanosec)


def ns_to_duration(ns: int) -> Duration:
    """A Duration with nanosec in [0, 1e9) (floor division, so sec is negative before zero)."""
    sec, nanosec = divmod(int(ns), NS)
    return Duration(sec=int(sec), nanosec=int(nanosec))


def time_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * NS + int(stamp.nanosec)


def ns_to_time(ns: int) -> Time:
    sec, nanosec = divmod(int(ns), NS)
    return Time(sec=int(sec), nanosec=int(nanosec))


def duration_msg(seconds: float) -> Duration:
    """A Duration from seconds, rounded to the nanosecond (1.9999999999 s → 2 s 0 ns)."""
    return ns_to_duration(int(round(float(seconds) * NS)))


def duration_to_seconds(duration: Duration) -> float:
    return duration.sec + duration.nanosec * 1e-9
