# SLURM execution through Snakemake's slurm executor plugin (pip install -e '.[slurm]'):
#
#   snakemake --workflow-profile workflow/profiles/slurm \
#       --default-resources slurm_partition=PARTITION slurm_account=ACCOUNT
#
# A *workflow* profile: it takes the place of profiles/default (whose settings it repeats),
# and leaves --profile to your cluster's own profile. Partition and account are yours to
# give, in that profile or on the command line: this file sets no `default-resources`,
# because a profile's default-resources replace any other's entirely (top-level keys merge,
# their contents do not). See README "Running on a cluster".
executor: slurm
# Concurrent cluster jobs. The default study is 15 simulate jobs (below), then 3 merge and
# 3 analyse; 100 leaves room for bigger studies and stays under common per-user limits.
jobs: 100
# Local rules (scenario_file, example, tables, figures: seconds each) run on the submit host.
local-cores: 2
# Shared file systems can show a job's outputs late.
latency-wait: 60
# As profiles/default (keep the two in step; this profile replaces that one):
printshellcmds: false
show-failed-logs: true
rerun-incomplete: true
# A simulate job killed at its time limit keeps the packings it had finished.
keep-incomplete: true
keep-going: false

# One packing takes 1-6 s (N = 1180 disks, measured), far less than a cluster job's
# scheduling and start-up overhead (tens of seconds to minutes), so each simulate job makes
# 100 seeds (2-10 minutes of work): batch.yaml, merged over the study's configuration. A
# profile's `config:` cannot do it (below the top level --config values stay strings, which
# the schema rejects), and a --configfile given on the command line replaces this entry:
# then list workflow/profiles/slurm/batch.yaml after your own config file.
configfile: batch.yaml

# Every rule is single-threaded (the numba kernels are serial): 1 CPU per job, the default.
# simulate_* rules (one per batch, names depend on the config) carry their resources in
# workflow/rules/simulate.smk. merge and analyse, measured at full scale (1100 realizations;
# results/benchmarks/{merge,analyse}/*.tsv of two runs, on a 2-core Xeon VM):
#   merge:   171 MB of packings in, max_rss 638-674 MB, 12.5 s  (quick study: 2 MB, 158 MB, 0.7 s)
#   analyse:  17 MB contacts.nc in, max_rss 602-797 MB,  4.5 s  (quick: 1.3 MB, 160 MB, 0.7 s)
# Since merge fills preallocated arrays and neither keeps HDF5's chunk cache, the same jobs
# measure merge 322 MB / 8.7-9.7 s and analyse 380 MB / 2.4-3.1 s (two snakemake runs);
# the requests below still follow the older, larger figures, a wider margin.
# Memory grows linearly with the input (at most 3 x for merge, 39 x for analyse, over a
# 150 MB base), so it is asked for in proportion to it with a margin of 2 (at least 2000 MB,
# 2.5 x the full study's). Runtime: a 5 minute floor (20 x the measured time) plus 1 minute
# per 200 MB (merge) / 5 MB (analyse) of input, for slower shared file systems and CPUs.
set-resources:
  merge:
    mem_mb: max(2000, 6 * input.size_mb)
    runtime: 5 + input.size_mb // 200
  analyse:
    mem_mb: max(2000, 80 * input.size_mb)
    runtime: 5 + input.size_mb // 5
