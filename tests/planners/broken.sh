#!/bin/sh
# A fake planner whose output is not a plan: a missing colon and an unclosed duration.
echo "0.000 (perceive yutu2 s1) [30.000]"
echo "30.001: (move yutu2 s1 s2) [20"
