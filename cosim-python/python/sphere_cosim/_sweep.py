"""``sweep``: cases of start values over one system or FMU, on threads here or on a Dask cluster."""
from __future__ import annotations

import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

from . import _native


def _reduced(columns: list, reduce: Union[Callable, Dict[str, Callable]]) -> list:
    """A case's run reduced column by column: ``reduce(values)`` for every recorded variable, or
    the dict's function for the columns it names."""
    from . import _as_array
    result = _as_array(columns)
    names = result.dtype.names[1:]
    if callable(reduce):
        return [reduce(result[n]) for n in names]
    return [reduce[n](result[n]) if n in reduce else result[n][-1] for n in names]


def run_cases(path: str, cases: List[Dict[str, Any]], settings: Dict[str, Any], jobs: Optional[int],
              reduce=None) -> tuple:
    """Runs where it is called (a Dask task calls it on its worker): ``(columns, rows)``, a row
    being ``[status, message, *values]``."""
    from . import _settings
    columns, outcomes = _native.sweep(os.fspath(path), cases, jobs=jobs, full=reduce is not None,
                                      **_settings(settings))
    rows = []
    for status, message, data in outcomes:
        if data is None:
            values = []
        elif reduce is not None:
            values = _reduced(data, reduce)
        else:
            values = list(data)
        rows.append([status, message or "", *values])
    return columns, rows


def _case_list(cases) -> tuple:
    """A DataFrame (columns ``INSTANCE.VAR``) or a list of dicts as (list of dicts, index)."""
    if hasattr(cases, "to_dict") and hasattr(cases, "index"):
        records = [{k: v for k, v in row.items() if v is not None and v == v}
                   for row in cases.to_dict(orient="records")]
        return records, cases.index
    records = [dict(c) for c in cases]
    return records, None


def chunks(items: list, n: int) -> List[list]:
    """``items`` in at most ``n`` contiguous parts of nearly equal size, in order."""
    size = -(-len(items) // max(1, n))
    return [items[i:i + size] for i in range(0, len(items), max(1, size))]


def distribute(client, items: list, task: Callable, *args: Any, chunks_per_worker: int = 4,
               parts: Optional[int] = None) -> list:
    """``task(chunk, *args)`` on the Dask ``client``'s workers for contiguous chunks of ``items``
    (``parts`` of them, default ``chunks_per_worker`` per worker); their results in the items'
    order, one per chunk. What ``sweep(client=...)`` and ``scripts/dask_sweep.py`` run on."""
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    split = chunks(items, parts or chunks_per_worker * workers)
    futures = [client.submit(task, part, *args, pure=False) for part in split]
    return client.gather(futures)


def _run_chunk(part: list, path: str, settings: Dict[str, Any], reduce) -> tuple:
    return run_cases(path, part, settings, 1, reduce)


def sweep(system, cases, output: Optional[Sequence[str]] = None, jobs: Optional[int] = None,
          reduce: Union[Callable, Dict[str, Callable], None] = None, client=None,
          chunks: Optional[int] = None, **settings: Any):
    """Run ``system`` (an .ssp, .ssd or .fmu) once per case; returns a pandas DataFrame in the
    cases' order (their index): ``status`` (ok, error, crashed, timeout), ``message``, then the
    final value of each recorded variable, or ``reduce(values)`` of it over the run (a function
    for every column, or a dict of functions by column; the others keep their final value).

    cases: a DataFrame with one column per start value (``INSTANCE.VAR``; for one FMU the bare
        name; NaN leaves a value at its default), or a list of dicts.
    output: the variables to record [default: every output].
    jobs: worker threads here [default: the CPUs]; each loads the system once and resets it
        between cases.
    client: a ``dask.distributed.Client``: the cases go to its workers in ``chunks`` contiguous
        parts [default: 4 per worker], each run there on one thread (the workers need this package
        and the system at the same path); the result is the local one.
    settings: ``simulate``'s (stop_time, step_size, start_values shared by every case, ...).
    """
    import pandas as pd
    path = os.fspath(system)
    records, index = _case_list(cases)
    settings = dict(settings, output=None if output is None else list(output))
    if client is None:
        columns, rows = run_cases(path, records, settings, jobs, reduce)
    else:
        columns, rows = None, []
        for part_columns, part_rows in distribute(client, records, _run_chunk, path, settings, reduce,
                                                  parts=chunks):
            columns = columns or part_columns
            rows.extend(part_rows)
    header = ["status", "message", *(columns or [])]
    rows = [r + [None] * (len(header) - len(r)) for r in rows]
    frame = pd.DataFrame(rows, columns=header)
    if index is not None:
        frame.index = index
    return frame
