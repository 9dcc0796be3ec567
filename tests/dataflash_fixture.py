"""A DataFlash ``.bin`` file written with pymavlink's own DataFlash serialisation
(``DFReader.DFFormat`` for the formats, ``DFReader_binary.make_format_msgbuf`` /
``make_msgbuf`` for the FMT and data messages: what pymavlink uses to write logs back), with
message formats as ArduPilot's ``LogStructure`` defines them (names and field types), from
hand-written kinematics: a straight leg, then an orbit, at a known true airspeed in a known
wind, with alpha = beta = 0 (nose along the air velocity).

This is not a real flight's log: no public ArduPilot DataFlash file small enough, with a
known licence, could be found on this machine (none ships in pymavlink's wheel or sdist, nor
in the other PyPI DataFlash readers' packages). It tests the reader's units, signs and method
columns against values set here, not against ArduPilot's own writer.
"""

import math
from types import SimpleNamespace

import numpy as np
from pymavlink import DFReader

TAS, E2T, WIND = 20.0, 1.04, (3.0, -2.0, 0.0)
WIND_CORE0 = (9.0, 9.0)            # a non-primary core's (wrong) wind: the reader must not take it
WIND_EKF2 = (2.5, -1.5)
PRIMARY = 1
STRAIGHT_S, ORBIT_S, THETA = 70.0, 40.0, 0.04
PSI0 = math.radians(350.0)          # the leg's heading: the yaw crosses 0/360 deg in the orbit
OMEGA = 2 * math.pi / 40.0          # orbit rate [rad/s], to the right

FORMATS = {   # name: (type, format, columns) as in ArduPilot's LogStructure
    "ATT": (1, "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF"),
    "GPS": (2, "QBBIHBcLLeffffB", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,Yaw,U"),
    "ARSP": (3, "QBffcffBBffB", "TimeUS,I,Airspeed,DiffPress,Temp,RawPress,Offset,U,H,Hp,TR,Pri"),
    "CTUN": (4, "Qccccffcfffi", "TimeUS,NavRoll,Roll,NavPitch,Pitch,ThO,RdrOut,ThD,As,SAs,E2T,GU"),
    "IMU": (5, "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz"),
    "XKF2": (6, "QBccccchhhhhhB", "TimeUS,C,AX,AY,AZ,VWN,VWE,MN,ME,MD,MX,MY,MZ,MI"),
    "XKF4": (7, "QBcccccfbbHBIHb", "TimeUS,C,SV,SP,SH,SM,SVT,errRP,OFN,OFE,FS,TS,SS,GPS,PI"),
    "NKF2": (8, "QBbccccchhhhhhB", "TimeUS,C,AZbias,GSX,GSY,GSZ,VWN,VWE,MN,ME,MD,MX,MY,MZ,MI"),
}


def state(t):
    """(phi, theta, psi, ground velocity NED, body rates) at time t [s]."""
    if t < STRAIGHT_S:
        psi, phi, r = PSI0, 0.0, 0.0
    else:
        psi, r = PSI0 + OMEGA * (t - STRAIGHT_S), OMEGA
        phi = math.atan(TAS * OMEGA / 9.80665)
    air = TAS * np.array([math.cos(THETA) * math.cos(psi), math.cos(THETA) * math.sin(psi), -math.sin(THETA)])
    return phi, THETA, psi, air + np.array(WIND), (0.0, 0.0, r)


def write(path):
    fmt_fmt = DFReader.DFFormat(0x80, "FMT", 89, "BBnNZ", "Type,Length,Name,Format,Columns")
    stub = SimpleNamespace(formats={0x80: fmt_fmt})
    fmts = {n: DFReader.DFFormat(k, n, 0, f, c) for n, (k, f, c) in FORMATS.items()}
    out = bytearray()
    for f in fmts.values():
        out += DFReader.DFReader_binary.make_format_msgbuf(stub, f)

    def msg(name, **v):
        f = fmts[name]
        vals = []
        for col, ch in zip(f.columns, f.format, strict=True):
            x = v.get(col, 0)
            mult = DFReader.FORMAT_TO_STRUCT[ch][1]
            if mult is not None:
                vals.append(int(round(x / mult)))
            else:
                vals.append(int(x) if ch in "BbHhIiQ" else float(x))
        out.extend(DFReader.DFReader_binary.make_msgbuf(None, f, vals))

    for k in range(int((STRAIGHT_S + ORBIT_S) * 50)):      # a 50-Hz scheduler
        t = k / 50.0
        us = 1_000_000 + k * 20_000
        phi, theta, psi, v, rates = state(t)
        if k % 2 == 0:     # 25 Hz
            msg("ATT", TimeUS=us, Roll=math.degrees(phi), Pitch=math.degrees(theta),
                Yaw=math.degrees(psi) % 360.0)
            msg("IMU", TimeUS=us, GyrX=rates[0], GyrY=rates[1], GyrZ=rates[2], AccZ=-9.8)
        if k % 10 == 0:    # 5 Hz
            spd = math.hypot(v[0], v[1])
            msg("GPS", TimeUS=us, Status=3, NSats=12, Alt=150.0, Spd=spd,
                GCrs=math.degrees(math.atan2(v[1], v[0])) % 360.0, VZ=v[2])
            msg("ARSP", TimeUS=us, Airspeed=TAS / E2T, Pri=1)
            msg("CTUN", TimeUS=us, ThO=55.0, E2T=E2T, As=TAS / E2T)
            for core, w in ((0, WIND_CORE0), (1, WIND[:2])):
                msg("XKF2", TimeUS=us, C=core, VWN=w[0], VWE=w[1])
                msg("XKF4", TimeUS=us, C=core, PI=PRIMARY)
            msg("NKF2", TimeUS=us, C=0, VWN=WIND_EKF2[0], VWE=WIND_EKF2[1])
    path.write_bytes(bytes(out))
    return path
