"""How vlab names the reference it is built on, wherever user-facing text cites it.

The algorithms, rigs and numbers come from one thesis; reports, lessons and
docs cite its sections, equations and figures by number, and name it with
:data:`REFERENCE_CITATION` so that a reader outside the group can look it up.
"""

__all__ = ["REFERENCE_CITATION", "REFERENCE_SHORT"]

#: the full citation (author, title, kind, institution, year)
REFERENCE_CITATION = ("P. A. Bonnet, The development of multi-axis real-time substructure "
                      "testing, DPhil thesis, University of Oxford, 2006")

#: the short form for a figure caption or a table note
REFERENCE_SHORT = "Bonnet (2006)"
