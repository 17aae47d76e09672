"""What ``balance`` writes for a reader besides the figures.

``summaries``
    the text report of each job, from its spec and summary: what the command line prints
    after a run and keeps in ``OUT.txt`` (:data:`.summaries.REPORTS`, one function per job).
``page``
    ``balance report``: one HTML page of every figure and table of the outputs, with the
    papers' printed values and the errata (:func:`.page.write_report`; the only user of
    markdown).

The paths of before, ``balancecli.report`` (now :mod:`.page`) and ``balancecli.reports``
(now :mod:`.summaries`), still import, as the same module objects, with a
DeprecationWarning naming the new path (:data:`balancecli.MOVED`); they go in the next
release (CHANGELOG.md).
"""
