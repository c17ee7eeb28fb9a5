"""A DataFlash (.bin) writer for tests: turns a recorded .tlog into the DataFlash log ArduCopter would have written
of the same flight, so that the offline oracle's .bin path is tested on a known flight (the embedded simulator
writes no DataFlash, and pymavlink has a DataFlash reader but no writer).

The format is ArduPilot's (libraries/AP_Logger, "DataFlash log format"): every message is ``0xA3 0x95 <type>`` and
its fields packed little-endian; FMT messages (type 128) first define each message type's name, format characters
and column names. The formats and columns below are ArduCopter 4.5's for the messages the oracle reads; the
values come from the MAVLink message ArduPilot fills from the same source.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

from pymavlink import mavutil

G = 9.80665
HEAD = b"\xa3\x95"
FMT_TYPE = 128
STRUCT = {"b": "b", "B": "B", "h": "h", "H": "H", "i": "i", "I": "I", "f": "f", "Q": "Q", "M": "b",
          "c": "h", "C": "H", "e": "i", "E": "I", "L": "i", "n": "4s", "N": "16s", "Z": "64s"}
FORMATS = {  # name: (format characters, columns), as ArduCopter 4.5 logs them
    "MSG": ("QZ", "TimeUS,Message"),
    "MODE": ("QMBB", "TimeUS,Mode,ModeNum,Rsn"),
    "ARM": ("QBIBB", "TimeUS,ArmState,ArmChecks,Forced,Method"),
    "ATT": ("QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF"),
    "IMU": ("QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz"),
    "MAG": ("QBhhhhhhhhhBI", "TimeUS,I,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOX,MOY,MOZ,Health,S"),
    "GPS": ("QBBIHBcLLeffffB", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,Yaw,U"),
    "POS": ("QLLfff", "TimeUS,Lat,Lng,Alt,RelHomeAlt,RelOriginAlt"),
    "XKF1": ("QBccCfffffffccce", "TimeUS,C,Roll,Pitch,Yaw,VN,VE,VD,dPD,PN,PE,PD,GX,GY,GZ,OH"),
    "BARO": ("QBfffcfIffB", "TimeUS,I,Alt,AltAMSL,Press,Temp,CRt,SMS,Offset,GndTemp,H"),
    "BAT": ("QBfffffcfBBB", "TimeUS,Inst,Volt,VoltR,Curr,CurrTot,EnrgTot,Temp,Res,RemPct,H,SH"),
    "CTUN": ("Qffffffefffhhf", "TimeUS,ThI,ABst,ThO,ThH,DAlt,Alt,BAlt,DSAlt,SAlt,TAlt,DCRt,CRt,N"),
    "RFND": ("QBCBB", "TimeUS,Instance,Dist,Stat,Orient"),
}
SCALE = {"c": 100, "C": 100, "e": 100, "E": 100, "L": 1e7}
"""Format characters stored as integers of a scaled value (centi-units, 1e-7 degrees)."""


class DataFlashWriter:
    """Writes DataFlash messages of :data:`FORMATS`; each FMT goes out before the first message of its type."""

    def __init__(self, path: Path):
        self._file = path.open("wb")
        self._types: dict[str, int] = {}

    def write(self, name: str, **values: float | int | str) -> None:
        chars, columns = FORMATS[name]
        if name not in self._types:
            self._types[name] = type_id = 129 + len(self._types)
            layout = struct.Struct("<" + "".join(STRUCT[c] for c in chars))
            self._file.write(HEAD + bytes([FMT_TYPE]) + struct.pack(
                "<BB4s16s64s", type_id, 3 + layout.size, name.encode(), chars.encode(), columns.encode()))
        packed = []
        for char, column in zip(chars, columns.split(",")):
            value = values.get(column, 0)
            if char in SCALE:
                value = round(value * SCALE[char])
            elif char in "nNZ":
                value = str(value).encode()
            elif char not in "f":
                value = int(round(value))
            packed.append(value)
        self._file.write(HEAD + bytes([self._types[name]]) + struct.pack(
            "<" + "".join(STRUCT[c] for c in chars), *packed))

    def close(self) -> None:
        self._file.close()


def tlog_to_dataflash(tlog: Path, out: Path, banner: str = "ArduCopter V4.5.6 (test fixture)") -> Path:
    """Write the DataFlash log of the flight recorded in ``tlog`` (one boot) to ``out``. A MAVLink message that
    carries no time is stamped with the next stamped message's time, as the oracle reads a .tlog."""
    log = mavutil.mavlink_connection(str(tlog))
    writer = DataFlashWriter(out)
    latest: dict = {}
    held: list = []
    mode = armed = None
    try:
        while (msg := log.recv_msg()) is not None:
            name = msg.get_type()
            if name == "BAD_DATA" or (name == "HEARTBEAT" and msg.type == mavutil.mavlink.MAV_TYPE_GCS):
                continue
            if getattr(msg, "time_boot_ms", None) is None:
                held.append(msg)
                continue
            us = msg.time_boot_ms * 1000
            if not latest:
                writer.write("MSG", TimeUS=us, Message=banner)
            for m in [msg, *held]:
                latest[m.get_type()] = m
                mode, armed = _write(writer, m, us, latest, mode, armed)
            held.clear()
    finally:
        log.close()
        writer.close()
    return out


def _write(w: DataFlashWriter, m, us: int, latest: dict, mode, armed):
    name = m.get_type()
    if name == "HEARTBEAT":
        now_armed = bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        if m.custom_mode != mode:
            w.write("MODE", TimeUS=us, Mode=m.custom_mode, ModeNum=m.custom_mode)
        if now_armed != armed:
            w.write("ARM", TimeUS=us, ArmState=int(now_armed))
        return m.custom_mode, now_armed
    if name == "ATTITUDE":
        w.write("ATT", TimeUS=us, Roll=math.degrees(m.roll), Pitch=math.degrees(m.pitch),
                Yaw=math.degrees(m.yaw) % 360)
    elif name == "SCALED_IMU":
        w.write("IMU", TimeUS=us, I=0, GyrX=m.xgyro / 1000, GyrY=m.ygyro / 1000, GyrZ=m.zgyro / 1000,
                AccX=m.xacc * G / 1000, AccY=m.yacc * G / 1000, AccZ=m.zacc * G / 1000)
        w.write("MAG", TimeUS=us, I=0, MagX=m.xmag, MagY=m.ymag, MagZ=m.zmag)
    elif name == "GPS_RAW_INT":
        w.write("GPS", TimeUS=us, I=0, Status=m.fix_type, NSats=m.satellites_visible, Lat=m.lat / 1e7,
                Lng=m.lon / 1e7, Alt=m.alt / 1000, Spd=m.vel / 100, GCrs=m.cog / 100)
    elif name == "GLOBAL_POSITION_INT":
        w.write("POS", TimeUS=us, Lat=m.lat / 1e7, Lng=m.lon / 1e7, Alt=m.alt / 1000, RelHomeAlt=m.relative_alt / 1000)
    elif name == "LOCAL_POSITION_NED" and "GLOBAL_POSITION_INT" in latest:
        gpi = latest["GLOBAL_POSITION_INT"]
        w.write("XKF1", TimeUS=us, C=0, VN=gpi.vx / 100, VE=gpi.vy / 100, VD=gpi.vz / 100, PN=m.x, PE=m.y, PD=m.z)
    elif name == "SCALED_PRESSURE":
        w.write("BARO", TimeUS=us, I=0, Press=m.press_abs * 100, Temp=m.temperature / 100, H=1)
    elif name == "SYS_STATUS":
        w.write("BAT", TimeUS=us, Inst=0, Volt=m.voltage_battery / 1000, Curr=m.current_battery / 100,
                RemPct=m.battery_remaining)
    elif name == "VFR_HUD":
        w.write("CTUN", TimeUS=us, ThO=m.throttle / 100, CRt=m.climb * 100)
    elif name == "RANGEFINDER":
        w.write("RFND", TimeUS=us, Instance=0, Dist=m.distance)
    elif name == "STATUSTEXT":
        w.write("MSG", TimeUS=us, Message=m.text)
    return mode, armed
