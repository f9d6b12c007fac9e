"""Reads catbench's per-sample table as its users would: the .parquet with
pyarrow and the .csv with pandas, and prints a JSON summary for the Rust test:
row counts, column names, the largest |error_x - (x_desired - x_estimated)|,
and the largest difference between the two files' error and thrust columns.
Usage: python analysis_table.py samples.parquet samples.csv
"""
import json
import sys

import numpy as np
import pandas as pd
import pyarrow.parquet as pq


def main(parquet_path, csv_path):
    table = pq.read_table(parquet_path)
    pdf = table.to_pandas()
    cdf = pd.read_csv(csv_path)
    compared = ["error_x", "error_y", "error_z", "error_psi", "error_s", "thrust_a", "thrust_b", "t"]
    out = {
        "parquet_rows": table.num_rows,
        "parquet_row_groups": pq.ParquetFile(parquet_path).num_row_groups,
        "csv_rows": int(len(cdf)),
        "parquet_columns": table.column_names,
        "csv_columns": [str(c) for c in cdf.columns],
        "stamp_ns_type": str(table.schema.field("stamp_ns").type),
        "max_error_identity": float(np.max(np.abs(pdf["error_x"] - (pdf["x_desired"] - pdf["x_estimated"])))),
        "max_parquet_csv_diff": float(max(np.max(np.abs(pdf[c].to_numpy() - cdf[c].to_numpy())) for c in compared)),
        "stamps_equal": bool((pdf["stamp_ns"].to_numpy() == cdf["stamp_ns"].to_numpy()).all()),
        "first_error_x": float(pdf["error_x"].iloc[0]),
    }
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
