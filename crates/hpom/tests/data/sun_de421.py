#!/usr/bin/env python3
"""Generates sun_de421.csv: reference sun positions at the Chang'E-4 landing site.

Run once (the CSV is checked in; the Rust tests compare hpom's analytic sun model to it):

    pip install de421==2008.1 jplephem==2.24 numpy
    python3 crates/hpom/tests/data/sun_de421.py > crates/hpom/tests/data/sun_de421.csv

Method (JPL DE421 with its lunar physical librations):
- UTC -> TDB as UTC + 69.184 s (TAI-UTC = 37 s from 2017 on, TT-TAI = 32.184 s; TDB-TT < 2 ms
  is ignored). The table only covers 2019-2024, when no leap second was added.
- Moon (barycentric) = Earth-Moon barycenter + geocentric Moon * EMRAT / (1 + EMRAT).
- Sun direction from the Moon: Sun at t - light time minus Moon at t (ICRF, km).
- ICRF -> lunar principal-axis (PA) frame with DE421's Euler angles (phi, theta, psi):
  v_PA = R3(psi) R1(theta) R3(phi) v_ICRF (coordinate rotations).
- PA -> mean-Earth/polar-axis (ME) frame, DE421's constant offsets (Williams et al., "DE421
  lunar orbit, physical librations, and surface coordinates", JPL IOM 335-JW,DB,WF-20080314-001):
  v_ME = R1(-0.30") R2(-78.56") R3(-67.92") v_PA.
- Local frame at the site (planetocentric longitude east, latitude): elevation = asin(s . up),
  azimuth = atan2(s . east, s . north), degrees from north through east.

Columns: utc, subsolar selenographic longitude (deg east, -180..180) and latitude (deg) in
the ME frame, then the sun's azimuth (from north, clockwise) and elevation at the site.
"""

import math
import datetime as dt

import numpy as np
import de421
from jplephem.ephem import Ephemeris

SITE_LON = 177.59  # deg east
SITE_LAT = -45.46  # deg
TT_MINUS_UTC = 69.184  # s, valid 2017-01-01 .. (no leap second since)
C_KM_S = 299792.458
ARCSEC = math.pi / 180 / 3600


def r1(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])


def r2(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def r3(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


PA_TO_ME = r1(-0.30 * ARCSEC) @ r2(-78.56 * ARCSEC) @ r3(-67.92 * ARCSEC)


def jd_of(t):
    unix = (t - dt.datetime(1970, 1, 1, tzinfo=dt.timezone.utc)).total_seconds()
    return 2440587.5 + (unix + TT_MINUS_UTC) / 86400.0


def sun_at(eph, t):
    jd = jd_of(t)
    emb = eph.position('earthmoon', jd).ravel()
    moon = emb + eph.position('moon', jd).ravel() * eph.moon_share
    sun = eph.position('sun', jd).ravel()
    tau = np.linalg.norm(sun - moon) / C_KM_S / 86400.0
    sun = eph.position('sun', jd - tau).ravel()
    s = sun - moon
    phi, theta, psi = eph.position('librations', jd).ravel()[:3]
    s_pa = r3(psi) @ r1(theta) @ r3(phi) @ s
    s_me = PA_TO_ME @ s_pa
    s_me = s_me / np.linalg.norm(s_me)
    lon0 = math.degrees(math.atan2(s_me[1], s_me[0]))
    lat0 = math.degrees(math.asin(s_me[2]))
    lo, la = math.radians(SITE_LON), math.radians(SITE_LAT)
    up = np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
    east = np.array([-math.sin(lo), math.cos(lo), 0.0])
    north = np.array([-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la)])
    el = math.degrees(math.asin(float(s_me @ up)))
    az = math.degrees(math.atan2(float(s_me @ east), float(s_me @ north))) % 360.0
    return lon0, lat0, az, el


def main():
    eph = Ephemeris(de421)
    utc = dt.timezone.utc
    times = []
    t = dt.datetime(2019, 12, 23, 0, 0, tzinfo=utc)
    while t <= dt.datetime(2019, 12, 26, 0, 0, tzinfo=utc):
        times.append(t)
        t += dt.timedelta(hours=3)
    t = dt.datetime(2019, 1, 3, 2, 26, 0, tzinfo=utc)  # the CE-4 landing
    while t <= dt.datetime(2024, 12, 31, tzinfo=utc):
        times.append(t)
        t += dt.timedelta(days=7, hours=7, minutes=13)
    print('utc,subsolar_lon_deg,subsolar_lat_deg,azimuth_deg,elevation_deg')
    for t in sorted(times):
        lon0, lat0, az, el = sun_at(eph, t)
        stamp = t.strftime('%Y-%m-%dT%H:%M:%S.000Z')
        print(f'{stamp},{lon0:.5f},{lat0:.5f},{az:.5f},{el:.5f}')


if __name__ == '__main__':
    main()
