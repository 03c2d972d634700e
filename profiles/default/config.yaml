cores: all
rerun-incomplete: true
printshellcmds: true
