# Snakemake 7 profile for an HTCondor pool (Snakemake's generic cluster executor).
#   snakemake -s workflows/Snakefile --profile workflows/profiles/htcondor \
#     --config sweep=workflows/sweeps/NAME.yaml mspipe=/shared/mspipe/build/bin/mspipe
# The repository, the build and the runs folder must be on a shared file system.
cluster: "workflows/profiles/htcondor/submit.sh"
cluster-status: "workflows/profiles/htcondor/status.sh"
cluster-cancel: "condor_rm"
jobs: 200
latency-wait: 60
keep-going: true
rerun-incomplete: true
