//! Where a log's MCAP files are: the file itself, or a rosbag2 folder's files
//! in the order its metadata.yaml lists them (else all `*.mcap`, sorted).

use std::path::{Path, PathBuf};

use crate::error::{RecordError, Result};

/// The MCAP files behind a path: the file itself, or a rosbag2 folder's
/// files in the order metadata.yaml lists them (else sorted by name).
pub fn log_files(path: &Path) -> Result<Vec<PathBuf>> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let listed = std::fs::read_to_string(path.join("metadata.yaml")).map(|y| yaml_file_list(&y)).unwrap_or_default();
    let mut files: Vec<PathBuf> = listed.iter().map(|f| path.join(f)).filter(|p| p.is_file()).collect();
    if files.is_empty() {
        let entries = std::fs::read_dir(path).map_err(|e| RecordError::io(path, e))?;
        files = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "mcap")).collect();
        files.sort();
    }
    if files.is_empty() {
        return Err(RecordError::bad_file(path, "folder holds no .mcap file"));
    }
    Ok(files)
}

/// The `relative_file_paths` entries of a rosbag2 metadata.yaml.
pub(crate) fn yaml_file_list(yaml: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_list = None;
    for line in yaml.lines() {
        let indent = line.len() - line.trim_start().len();
        let t = line.trim();
        if t.starts_with("relative_file_paths:") {
            in_list = Some(indent);
        } else if let Some(base) = in_list {
            match t.strip_prefix("- ") {
                Some(item) if indent >= base => out.push(item.trim().trim_matches(['"', '\'']).to_string()),
                _ => in_list = None,
            }
        }
    }
    out
}

/// The first `key: value` of a rosbag2 metadata.yaml (any depth), unquoted;
/// `None` when absent.
pub(crate) fn yaml_scalar(yaml: &str, key: &str) -> Option<String> {
    yaml.lines().find_map(|line| {
        let rest = line.trim().strip_prefix(key)?.strip_prefix(':')?;
        Some(rest.trim().trim_matches(['"', '\'']).to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosbag2_yaml_file_list_is_read() {
        let y = "rosbag2_bagfile_information:\n  version: 5\n  relative_file_paths:\n    - bag_0.mcap\n    - \"bag_1.mcap\"\n  duration:\n    nanoseconds: 1\n";
        assert_eq!(yaml_file_list(y), ["bag_0.mcap", "bag_1.mcap"]);
    }

    #[test]
    fn rosbag2_yaml_scalars_are_read() {
        let y = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  compression_mode: ''\n  compression_format: \"zstd\"\n";
        assert_eq!(yaml_scalar(y, "storage_identifier").as_deref(), Some("sqlite3"));
        assert_eq!(yaml_scalar(y, "compression_mode").as_deref(), Some(""));
        assert_eq!(yaml_scalar(y, "compression_format").as_deref(), Some("zstd"));
        assert_eq!(yaml_scalar(y, "storage"), None);
    }
}
