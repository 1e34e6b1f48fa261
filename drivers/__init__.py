"""wireplan drivers: stream a JointTrajectory to something that moves (servos or MuJoCo)."""

from planner.errors import WireplanError


class DriverError(WireplanError):
    """A hardware or bus fault: missing servo, timeout, corrupt reply, hardware error bit, lost port.

    ``servo_id``, ``address`` and ``result`` (the SDK's result code or text) are set where known.
    """

    def __init__(
        self, message: str, *, servo_id: int | None = None, address: int | None = None, result: object | None = None
    ):
        super().__init__(message)
        self.servo_id = servo_id
        self.address = address
        self.result = result


__all__ = ["DriverError"]
