# Picked up automatically (through the top-level `profiles` link to workflow/profiles).
cores: all
printshellcmds: false
show-failed-logs: true
# A job interrupted with its snakemake (Ctrl-C, SIGKILL, power loss) reruns on the next call.
rerun-incomplete: true
# A failed job keeps its outputs: a simulate batch in which one seed failed, or whose
# process was killed (OOM, SIGTERM, a wall-time limit), keeps the packings it had
# finished; they are complete (written atomically) and the rerun makes only the rest.
keep-incomplete: true
keep-going: false
