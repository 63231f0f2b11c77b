# Picked up automatically (through the top-level `profiles` link to workflow/profiles).
cores: all
printshellcmds: false
show-failed-logs: true
rerun-incomplete: true
keep-going: false
