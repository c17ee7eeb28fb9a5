"""What every simulated vehicle shares: the fixed time step, gravity, the home and its local frame, wind and a
LiPo battery. All randomness comes from the RNG passed in (seeded from SIM_SEED at every boot)."""
from __future__ import annotations

from math import degrees, radians

# compiled: the C library's functions (and M_PI, which is math.pi), called as CPython's math module calls them;
# interpreted: that module's
from cython.cimports.libc.math import cos, pi, sin, sqrt
import random
from dataclasses import dataclass

GRAVITY = 9.80665  # m/s/s
DT = 1.0 / 200.0  # s, fixed step of physics and controllers (half ArduCopter's loop rate, for speed)
EARTH_RADIUS = 6378137.0  # m


@dataclass
class Home:
    lat: float
    lon: float
    alt: float  # m AMSL
    heading: float  # deg


def lat_lon_of(home: Home, n: float, e: float) -> tuple[float, float]:
    """Latitude and longitude (deg) of the point n, e metres north and east of home (flat earth near home)."""
    lat = home.lat + degrees(n / EARTH_RADIUS)
    lon = home.lon + degrees(e / (EARTH_RADIUS * cos(radians(home.lat))))
    return lat, lon


def ne_of(home: Home, lat: float, lon: float) -> tuple[float, float]:
    """Metres north and east of home of a latitude and longitude (deg)."""
    n = radians(lat - home.lat) * EARTH_RADIUS
    e = radians(lon - home.lon) * EARTH_RADIUS * cos(radians(home.lat))
    return n, e


class Wind:
    """Mean wind plus first-order turbulence; gusts when asked (the copter's GUST fault)."""

    GUST_SPEED_MIN = 10.0  # m/s
    GUST_SPEED_MAX = 14.0  # m/s
    GUST_INTERVAL_MIN = 4.0  # s between gust onsets
    GUST_INTERVAL_MAX = 8.0  # s
    GUST_DURATION = 1.5  # s
    TURB_TAU = 2.0  # s, correlation time of the turbulence

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng
        self.turb_n = self.turb_e = self.turb_d = 0.0
        self.gust_n = self.gust_e = 0.0
        self.next_gust = rng.uniform(self.GUST_INTERVAL_MIN, self.GUST_INTERVAL_MAX)
        self.gust_end = 0.0

    def update(self, t: float, speed: float, from_deg: float, turbulence: float, gusts: bool, dt: float = DT
               ) -> tuple[float, float, float]:
        """The wind (m/s NED) at time t, the turbulence advanced by dt s."""
        to_rad = radians(from_deg + 180.0)
        n, e = speed * cos(to_rad), speed * sin(to_rad)
        if turbulence > 0.0:
            a = dt / self.TURB_TAU
            s = turbulence * sqrt(2.0 * a)
            g = self.rng.gauss
            self.turb_n += -a * self.turb_n + s * g(0.0, 1.0)
            self.turb_e += -a * self.turb_e + s * g(0.0, 1.0)
            self.turb_d += -a * self.turb_d + 0.3 * s * g(0.0, 1.0)
        if gusts:
            if t >= self.next_gust:
                heading = self.rng.uniform(0.0, 2.0 * pi)
                strength = self.rng.uniform(self.GUST_SPEED_MIN, self.GUST_SPEED_MAX)
                self.gust_n, self.gust_e = strength * cos(heading), strength * sin(heading)
                self.gust_end = t + self.GUST_DURATION
                self.next_gust = t + self.rng.uniform(self.GUST_INTERVAL_MIN, self.GUST_INTERVAL_MAX)
            if t < self.gust_end:
                n += self.gust_n
                e += self.gust_e
        return n + self.turb_n, e + self.turb_e, self.turb_d


# The battery's pack: (state of charge, open-circuit volts per cell), from a typical LiPo discharge curve
OCV_CURVE = ((0.0, 3.0), (0.05, 3.3), (0.1, 3.55), (0.2, 3.68), (0.4, 3.78), (0.6, 3.88), (0.8, 4.0), (1.0, 4.2))
OCV_SOC = tuple(soc for soc, _ in OCV_CURVE)  # the curve's columns apart: the step reads them by index, unboxed
OCV_CELL = tuple(cell for _, cell in OCV_CURVE)
CELLS = 3
RESISTANCE = 0.03  # ohm, internal resistance that sags the voltage under load


class Battery:
    """LiPo pack: open-circuit voltage from charge state, sag through internal resistance."""

    def __init__(self, idle_current: float) -> None:
        self.idle_current = idle_current  # A drawn by the avionics alone
        self.reset(3.3, 12.6)

    def reset(self, capacity_ah: float, full_voltage: float) -> None:
        self.capacity_ah = capacity_ah
        self.full_voltage = full_voltage
        self.consumed_ah = 0.0
        self.current = self.idle_current
        self.voltage = full_voltage

    def soc(self) -> float:
        return max(0.0, 1.0 - self.consumed_ah / self.capacity_ah)

    def step(self, current: float, dt: float) -> None:
        """Draw ``current`` A for ``dt`` s."""
        self.current = current
        self.consumed_ah += self.current * dt / 3600.0
        soc = self.soc()
        cell = OCV_CELL[0]
        for i in range(1, len(OCV_SOC)):
            s1 = OCV_SOC[i]
            if soc <= s1:
                s0, v0, v1 = OCV_SOC[i - 1], OCV_CELL[i - 1], OCV_CELL[i]
                cell = v0 + (v1 - v0) * (soc - s0) / (s1 - s0)
                break
        ocv = cell * CELLS * self.full_voltage / (4.2 * CELLS)
        self.voltage = max(0.0, ocv - self.current * RESISTANCE)
