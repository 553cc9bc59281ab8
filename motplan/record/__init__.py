"""The run record: the typed content of a run folder and the only code that reads or
writes ``result.json`` and ``samples.npz`` (docs/design.md section 9).

- :class:`RunRecord` (``result.json``): header, :class:`~symbolic.task.Task`,
  :class:`AlgorithmRecord` per algorithm (:class:`Front`, :class:`Metrics`, the pick
  :class:`Solution` and its :class:`Refinement`), :class:`PolishRecord`,
  :class:`MemberRefinement`;
- :func:`load_run`, :func:`load_header` (scenario and completeness only),
  :meth:`RunRecord.write`, :func:`load_samples`; the atomic writers;
- :class:`Trajectory`: a motion's exchange record (docs/design.md section 3).

Arrays stay numpy arrays until the file is written.
"""
from .algorithm import AlgorithmRecord, FixedEffort, Front, Metrics, Rejected
from .files import (FORMAT_VERSION, READABLE_VERSIONS, RESULT_FILE, SAMPLES_FILE, RunFolderError,
                    write_bytes_atomic, write_json_atomic, write_samples)
from .polish import (EndResult, MemberRefinement, MinTimeResult, PolishedFront, PolishRecord,
                     PolishSolution, Start)
from .run import (MEMBER_FORMAT, HVNormalisation, Member, RunHeader, RunRecord, load_header,
                  load_run, load_samples, parse_member)
from .solution import Refinement, Solution
from .task import task_from_json, task_to_json
from .trajectory import Trajectory

__all__ = ["AlgorithmRecord", "FixedEffort", "Front", "Metrics", "Rejected", "FORMAT_VERSION",
           "READABLE_VERSIONS", "RESULT_FILE", "SAMPLES_FILE", "RunFolderError",
           "write_bytes_atomic", "write_json_atomic", "write_samples", "MemberRefinement",
           "PolishedFront", "PolishRecord", "PolishSolution", "Start", "MinTimeResult", "EndResult",
           "MEMBER_FORMAT", "HVNormalisation", "Member", "RunHeader", "RunRecord", "load_header",
           "load_run", "load_samples", "parse_member", "Refinement",
           "Solution", "task_from_json", "task_to_json", "Trajectory"]
