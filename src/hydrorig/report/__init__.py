"""The reproduction report's assembly: the HTML page (:mod:`~hydrorig.report.html`), the run of every
experiment (:mod:`~hydrorig.report.reproduce`) and the reproduction targets
(:mod:`~hydrorig.report.targets`); the figures it shows are drawn by :mod:`hydrorig.plotting`,
the claims are scored by :mod:`hydrorig.claims`."""
