"""FMI: export of blockrc models as FMUs (:mod:`blockrc.fmi.export`) and FMUs as
blocks of a diagram (:mod:`blockrc.fmi.importing`)."""
