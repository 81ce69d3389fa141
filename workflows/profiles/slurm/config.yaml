# Snakemake 7 profile for a SLURM cluster (Snakemake's own --slurm executor).
#   snakemake -s workflows/Snakefile --profile workflows/profiles/slurm \
#     --config sweep=workflows/sweeps/NAME.yaml mspipe=/shared/mspipe/build/bin/mspipe
# The repository, the build and the runs folder must be on storage the nodes share.
# Set your account and partition (or pass --default-resources slurm_account=... slurm_partition=...).
slurm: true
jobs: 200
latency-wait: 60
keep-going: true
rerun-incomplete: true
printshellcmds: true
default-resources:
  - slurm_account=CHANGE_ME
  - slurm_partition=CHANGE_ME
  - mem_mb=4000
