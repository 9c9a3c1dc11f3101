#!/bin/sh
# A fake planner that never ends: it starts a child that records its pid in the file $1
# (so the test can check that the kill reached it too) and waits.
sleep 600 &
echo $! > "$1"
wait
