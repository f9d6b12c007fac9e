"""Reads a `catbench replay … --summary FILE.parquet` with DuckDB, as it is,
and prints one JSON line per row: file, error, samples, z_rmse, s_rmse.

Usage: summary_duckdb.py SUMMARY.parquet
"""

import json
import sys

import duckdb


def main() -> int:
    rows = duckdb.sql(f"SELECT file, error, samples, z_rmse, s_rmse FROM read_parquet('{sys.argv[1]}') ORDER BY file").fetchall()
    for file, error, samples, z_rmse, s_rmse in rows:
        print(json.dumps({"file": file, "error": error, "samples": samples, "z_rmse": z_rmse, "s_rmse": s_rmse}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
