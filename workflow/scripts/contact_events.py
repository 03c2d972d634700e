import sys

sys.stderr = open(snakemake.log[0], "w")

from vbi import io, study, verification

tables = dict(zip(snakemake.params.studies, snakemake.input.tables))
events = study.contact_events(tables)
io.write_text(events.to_csv(index=False), snakemake.output.csv)
io.write_text(verification.html_table(events, "Contact events"), snakemake.output.html)
flagged = verification.flagged_cases(tables)
io.write_text(flagged.to_csv(index=False), snakemake.output.flagged_csv)
io.write_text(verification.html_table(flagged, "Flagged cases"), snakemake.output.flagged_html)
