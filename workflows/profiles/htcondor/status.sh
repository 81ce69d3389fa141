#!/usr/bin/env bash
# Snakemake --cluster-status for HTCondor: prints running, success or failed for cluster id $1.
set -euo pipefail
id=$1
state=$(condor_q "$id" -af JobStatus 2>/dev/null | head -n 1)
if [ -z "$state" ]; then  # left the queue: its exit code from the history
  code=$(condor_history "$id" -limit 1 -af ExitCode 2>/dev/null | head -n 1)
  [ "$code" = "0" ] && echo success || echo failed
  exit 0
fi
case $state in
  1 | 2 | 6) echo running ;;  # idle, running, transferring output
  4) echo success ;;          # completed
  *) echo failed ;;           # removed, held, suspended
esac
