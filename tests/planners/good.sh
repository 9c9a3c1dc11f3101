#!/bin/sh
# A fake planner that prints the plan file $1 (a valid plan).
cat "$1"
