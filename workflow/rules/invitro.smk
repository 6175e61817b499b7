# The seed paper's in-vitro set-up run by the production solver (verification/invitro.py):
# its Fig. 7 side by side, the inflated ring's closed forms, the water-pressure x gap map;
# `snakemake invitro`, run by `make verify`. The ring's shapes against the CFD are channels
# ring_tT of `snakemake verify` (rules/reduced.smk).

rule invitro_figures:
    """The in-vitro set-up's figures and table (results/invitro/)."""
    input:
        cases=["cases/invitro/latex_cylinder.yaml", "cases/invitro/pressure_gap_sweep.yaml"],
        code=code_digest("invitro", INVITRO_CODE),
    output:
        figure7=report("results/invitro/figure7.png", caption="../report/invitro.rst",
                       category="The in-vitro set-up", labels={"figure": "Figure 7"}),
        figure7_csv="results/invitro/figure7.csv",
        report="results/invitro/invitro.md",
        sweep=directory("results/invitro/pressure_gap_sweep"),
    threads: 2
    log:
        "results/logs/invitro.log",
    run:
        with steps.logged(log[0]):
            invitro.invitro_step(Path("results/invitro"), jobs=threads)
