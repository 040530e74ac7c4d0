"""The test hosts of spfp_bringup.hosts under the tests' names."""

from __future__ import annotations

from spfp_bringup.hosts import DDS_ENV, HostNetwork, unavailable

TestNetwork = HostNetwork

__all__ = ["DDS_ENV", "TestNetwork", "unavailable"]
