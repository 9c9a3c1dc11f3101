#!/bin/sh
# A fake planner that fails.
echo "fake planner: out of spoons" >&2
exit 7
