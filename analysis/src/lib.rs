//! Analysis of replayed flights: per-axis error statistics, tables, reports
//! (terminal, JSON, Markdown, HTML) and controller regression.
