#!/bin/sh
# A fake planner that writes a well-formed but invalid plan of rover-comm p01 to $1: the
# downlink starts at 50.002, before the window opens at 66.
cat > "$1" <<'PLAN'
0.000: (perceive yutu2 s1) [30.000]
30.001: (move yutu2 s1 s2) [20.000]
50.002: (downlink yutu2) [20.000]
PLAN
