#!/usr/bin/env bash
# Snakemake --cluster command for HTCondor: submits the job script $1 and
# prints its cluster id (what cluster-status and cluster-cancel receive).
# Requests the job's threads and mem_mb from its Snakemake properties.
set -euo pipefail
jobscript=$1
logs=${MSPIPE_CONDOR_LOGS:-.snakemake/condor}
mkdir -p "$logs"
read -r cpus mem < <(/usr/bin/python3 -c '
import json, sys
from snakemake.utils import read_job_properties
p = read_job_properties(sys.argv[1])
print(p.get("threads", 1), p.get("resources", {}).get("mem_mb", 4000))' "$jobscript")
name=$(basename "$jobscript")
condor_submit -terse <<SUBMIT | head -n 1 | cut -d. -f1
universe = vanilla
executable = $jobscript
getenv = true
request_cpus = $cpus
request_memory = $mem
output = $logs/$name.out
error = $logs/$name.err
log = $logs/$name.log
queue
SUBMIT
