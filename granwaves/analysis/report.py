"""Former home of the analysis pipeline; kept so that old imports keep working.

The pipeline is :mod:`granwaves.analysis.pipeline`, its result
:mod:`granwaves.analysis.result`, its tables :mod:`granwaves.analysis.tables`.
"""

from granwaves.analysis.pipeline import (  # noqa: F401
    AnalysisOptions,
    FluxOptions,
    analyze_directory,
    analyze_runs,
    write_outputs,
)
