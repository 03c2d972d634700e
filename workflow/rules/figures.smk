# Stage 4: the figures (PNG for the report, PDF for papers), one job per study, each in
# results/figures/<study>/ (two studies may draw the same figure); the study tables (how many
# cases each physics flag marks, and those a study lists); the verification table; the tables
# of the cases the runs flagged. Tables are written as CSV and as HTML, which the report shows
# in place. A figure that compares studies (vbi.figures.FIGURES[name].also) is drawn by the
# job of the study that lists it and reads the other studies' datasets too. figure_studies
# checks, before anything runs, that each study gives its figures what they need.

for _study, _figures in study_figures().items():
    _studies = figure_studies(_study)

    rule:
        name:
            f"figures_{_study}"
        input:
            datasets=[f"{RESULTS}/{study}.nc" for study in _studies],
            flags=[flag_table(study) for study in _studies],
        output:
            [
                report(
                    f"{RESULTS}/figures/{_study}/{figure}.png",
                    caption=figure_caption(figure),
                    category="Figures",
                    subcategory=_study,
                    labels={"figure": figure, "study": _study},
                )
                for figure in _figures
            ]
            + [f"{RESULTS}/figures/{_study}/{figure}.pdf" for figure in _figures],
        log:
            f"logs/figures/{_study}.log",
        localrule: True
        params:
            study=_study,
            figures=_figures,
            studies=_studies,
            flags=flag_caption(_studies),
        script:
            "../scripts/figure.py"


for _study, _tables in study_tables().items():

    rule:
        name:
            f"tables_{_study}"
        input:
            dataset=f"{RESULTS}/{_study}.nc",
        output:
            csv=[f"{RESULTS}/{_study}_{table}.csv" for table in _tables],
            html=[
                (
                    f"{RESULTS}/{_study}_{table}.html"
                    if table == "flags"  # shown in the captions of the study's figures
                    else report(
                        f"{RESULTS}/{_study}_{table}.html",
                        caption=f"../report/{table}.rst",
                        category="Tables",
                        labels={"table": table, "study": _study},
                    )
                )
                for table in _tables
            ],
        log:
            f"logs/tables/{_study}.log",
        localrule: True
        params:
            study=_study,
            tables=_tables,
        script:
            "../scripts/tables.py"


rule verification:
    input:
        datasets=[f"{RESULTS}/{study}.nc" for study in STUDIES],
    output:
        csv=f"{RESULTS}/verification.csv",
        html=report(
            f"{RESULTS}/verification.html",
            caption="../report/verification.rst",
            category="Tables",
            labels={"table": "verification"},
        ),
    log:
        "logs/verification.log",
    localrule: True
    params:
        studies=list(STUDIES),
    script:
        "../scripts/verification.py"


rule contact_events:
    input:
        tables=[f"{RESULTS}/{study}_peaks.csv" for study in STUDIES],
    output:
        csv=f"{RESULTS}/contact_events.csv",
        html=report(
            f"{RESULTS}/contact_events.html",
            caption="../report/contact_events.rst",
            category="Tables",
            labels={"table": "contact events"},
        ),
        flagged_csv=f"{RESULTS}/flagged_cases.csv",
        flagged_html=report(
            f"{RESULTS}/flagged_cases.html",
            caption="../report/flagged_cases.rst",
            category="Tables",
            labels={"table": "flagged cases"},
        ),
    log:
        "logs/contact_events.log",
    localrule: True
    params:
        studies=list(STUDIES),
    script:
        "../scripts/contact_events.py"
